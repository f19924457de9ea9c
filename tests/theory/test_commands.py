"""Tests of theory.commands: ``ratebound solve``."""

from __future__ import annotations

import json

import pytest

from empirics.cli import main
from theory.dpomdp_format import write_dpomdp
from theory.problems import dec_tiger


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def test_solve_json_on_shared_file(shared_dpomdp_dir, capsys):
    """``ratebound solve dectiger.dpomdp --horizon 3 --json`` prints value, horizon, seconds."""
    rc = main(["solve", str(shared_dpomdp_dir / "dectiger.dpomdp"), "--horizon", "3", "--json"])
    out = _json(capsys)
    assert rc == 0 and set(out) == {"value", "horizon", "seconds"}
    assert out["horizon"] == 3 and abs(out["value"] - 5.190812) < 1e-6 and out["seconds"] >= 0


def test_discount_override(tmp_path, capsys):
    """--discount replaces the file's discount: a lower discount gives the discounted optimum,
    equal to solving the constructor's model at that discount."""
    path = write_dpomdp(dec_tiger(horizon=2), tmp_path / "tiger.dpomdp")
    main(["solve", str(path), "--horizon", "2", "--json"])
    plain = _json(capsys)
    main(["solve", str(path), "--horizon", "2", "--discount", "0.5", "--json"])
    half = _json(capsys)
    assert plain["value"] == pytest.approx(-4.0)
    assert half["value"] == pytest.approx(-3.0)  # listen twice: -2 - 0.5 * 2


def test_text_output_and_errors(tmp_path, capsys):
    """Without --json one line of text; a missing file or a bad horizon exits 2 with a
    message."""
    path = write_dpomdp(dec_tiger(horizon=1), tmp_path / "tiger.dpomdp")
    assert main(["solve", str(path), "--horizon", "1"]) == 0
    assert "optimal value -2.000000 at horizon 1" in capsys.readouterr().out
    assert main(["solve", str(tmp_path / "missing.dpomdp"), "--horizon", "1"]) == 2
    assert "No such file" in capsys.readouterr().err
    assert main(["solve", str(path), "--horizon", "0"]) == 2
    assert "horizon is 0" in capsys.readouterr().err
