"""Tests of theory.commands: ``ratebound solve``, its guards and its exit codes."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from empirics.cli import main
from theory.dpomdp_format import write_dpomdp
from theory.problems import dec_tiger

REPO = Path(__file__).resolve().parents[2]
MADP = REPO / "tests" / "data" / "madp"


def _json(capsys) -> dict:
    return json.loads(capsys.readouterr().out)


def _run(*argv: str) -> subprocess.CompletedProcess:
    """The real command in a fresh interpreter (exit code and stderr as a user sees them)."""
    return subprocess.run(
        [sys.executable, "-m", "empirics.cli", "solve", *argv],
        capture_output=True,
        text=True,
        cwd=REPO,
        timeout=120,
    )


def _one_line(stderr: str) -> str:
    lines = stderr.strip().splitlines()
    assert len(lines) == 1, stderr
    return lines[0]


def test_solve_json_on_shared_file(shared_dpomdp_dir, capsys):
    """``ratebound solve dectiger.dpomdp --horizon 3 --json`` prints value, horizon, seconds
    and whether the value is an exact evaluation (it is: the file's rows sum to one)."""
    rc = main(["solve", str(shared_dpomdp_dir / "dectiger.dpomdp"), "--horizon", "3", "--json"])
    out = _json(capsys)
    assert rc == 0 and set(out) == {"value", "horizon", "seconds", "exact"}
    assert out["horizon"] == 3 and abs(out["value"] - 5.190812) < 1e-6 and out["seconds"] >= 0
    assert out["exact"] is True


def test_discounted_recycling_matches_madp(capsys):
    """Recycling robots, horizon 5, discount 0.9 (the file's): 13.7642666, MADP's published
    optimum for discount 0.9 (this once failed the solver's self-check)."""
    assert main(["solve", str(MADP / "recycling.dpomdp"), "--horizon", "5", "--json"]) == 0
    assert abs(_json(capsys)["value"] - 13.7642666) < 1e-9


def test_discount_override(tmp_path, capsys):
    """--discount replaces the file's discount: a lower discount gives the discounted optimum,
    equal to solving the constructor's model at that discount."""
    path = write_dpomdp(dec_tiger(horizon=2), tmp_path / "tiger.dpomdp")
    main(["solve", str(path), "--horizon", "2", "--json"])
    plain = _json(capsys)
    main(["solve", str(path), "--horizon", "2", "--discount", "0.5", "--json"])
    half = _json(capsys)
    assert plain["value"] == pytest.approx(-4.0)
    assert half["value"] == -3.0 and half["exact"]  # listen twice: -2 - 0.5 * 2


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


def test_gzip_file_is_read(capsys):
    """A gzip-compressed file (MADP ships its large problems so) is read: box pushing h=2 is
    17.6, MADP's published optimum."""
    gz = str(MADP / "boxPushingUAI07.dpomdp.gz")
    assert main(["solve", gz, "--horizon", "2", "--json"]) == 0
    assert abs(_json(capsys)["value"] - 17.6) < 1e-6


# ------------------------------------------------------------------ guards (real command)
def test_horizon_beyond_memory_is_refused():
    """``--horizon 50`` on Dec-Tiger is refused with exit 1 and one line naming the estimate
    and the limit, instead of a numpy MemoryError traceback."""
    res = _run(str(MADP / "dectiger.dpomdp"), "--horizon", "50", "--max-memory", "1G")
    line = _one_line(res.stderr)
    assert res.returncode == 1, res.stderr
    assert "needs about" in line and "memory limit of 1.0 GiB" in line and "--max-memory" in line


def test_huge_file_is_refused_before_allocating(tmp_path):
    """A header declaring 20,000 states is refused from its sizes alone (exit 1, one line
    with the estimate and the default 4 GiB limit), before any table is allocated."""
    path = tmp_path / "huge.dpomdp"
    path.write_text(
        "agents: 2\ndiscount: 1\nvalues: reward\nstates: 20000\nstart: uniform\n"
        "actions:\n2\n2\nobservations:\n2\n2\nT: * :\nidentity\nO: * :\nuniform\n"
    )
    res = _run(str(path), "--horizon", "2")
    line = _one_line(res.stderr)
    assert res.returncode == 1
    assert "20000 states" in line and "needs about" in line and "limit of 4.0 GiB" in line


def test_bad_max_memory_is_a_usage_error():
    """An unreadable --max-memory is a usage error (exit 2)."""
    res = _run(str(MADP / "dectiger.dpomdp"), "--horizon", "2", "--max-memory", "lots")
    assert res.returncode == 2 and "cannot read 'lots' as a memory size" in res.stderr


def test_non_utf8_file_names_file_and_byte(tmp_path):
    """A file with a byte that is not UTF-8 gives exit 2 and one line naming the file, the
    byte offset and the line, not a UnicodeDecodeError traceback."""
    text = (MADP / "dectiger.dpomdp").read_bytes()
    cut = text.index(b"states:")
    path = tmp_path / "latin1.dpomdp"
    path.write_bytes(text[:cut] + b"# caf\xe9\n" + text[cut:])
    res = _run(str(path), "--horizon", "2")
    line = _one_line(res.stderr)
    line_no = text[:cut].count(b"\n") + 1
    assert res.returncode == 2
    assert f"{path}: byte {cut + 5} (line {line_no}): 0xe9 is not UTF-8 text" in line


def test_nul_byte_names_file_and_byte(tmp_path):
    """A NUL byte (a binary or corrupted file) gives exit 2 and one line with its offset."""
    path = tmp_path / "nul.dpomdp"
    path.write_bytes(b"agents: 2\n\x00discount: 1\n")
    res = _run(str(path), "--horizon", "2")
    assert res.returncode == 2
    assert f"{path}: byte 10 (line 2): control character 0x00" in _one_line(res.stderr)


def test_truncated_file_warns(tmp_path):
    """A file cut inside its reward list still parses (omitted R entries are zero, as the
    format allows), so it solves -- to another value -- with a one-line warning naming the
    file and its last line."""
    text = (MADP / "recycling.dpomdp").read_text()
    cut = text[: text.index("R: 2 2 : 3 : * : * : -3.55") + len("R: 2 2 : 3 : * : * : -3.")]
    path = tmp_path / "cut.dpomdp"
    path.write_text(cut)
    res = _run(str(path), "--horizon", "2", "--json")
    assert res.returncode == 0, res.stderr
    line = _one_line(res.stderr)
    assert line.startswith(f"ratebound solve: warning: {path}:{cut.count(chr(10)) + 1}: ")
    assert "ends without a newline" in line
