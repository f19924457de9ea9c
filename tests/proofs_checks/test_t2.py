"""Tests of proofs_checks/t2.py: the recursion, value bound, lower bound, and the CLI."""

from __future__ import annotations

import argparse
import json
from fractions import Fraction as F

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from proofs_checks import t2
from theory.dobrushin import FilterInstance
from theory.hmm_strategies import filter_instances, probability_vectors, stochastic_matrices


def _obj(rows):
    return np.array([[F(x) for x in r] for r in rows], dtype=object)


@settings(max_examples=25)
@given(filter_instances(exact=False))
def test_recursion_on_random_hmms(inst):
    """e_t <= rho e_{t-1} + eps_t, its triangle/contraction parts and the unrolled geometric
    sum hold on random HMMs with per-step codes under the support condition."""
    res = t2.check_recursion(inst, 4)
    assert res.ok, res.witness


@settings(max_examples=10)
@given(filter_instances(exact=True, max_states=2, max_observations=3))
def test_recursion_exact(inst):
    """The same inequalities hold with zero slack in exact arithmetic."""
    res = t2.check_recursion(inst, 3)
    assert res.ok, res.witness


@settings(max_examples=15)
@given(
    filter_instances(exact=False, stable=True, with_reward=True), st.sampled_from([0.5, 0.9, 0.99])
)
def test_stable_instances_unrolled_and_value_bound(inst, gamma):
    """Under rho < 1: e_t <= eps_bar min(t, 1/(1-rho)), and the discounted value loss is at
    most 2 kappa/(1 - gamma rho) sum_k gamma^(k-1) eps_k."""
    assert inst.rho < 1
    rec = t2.check_recursion(inst, 4)
    assert rec.ok and "e_t <= eps_bar" not in str(rec.witness)
    val = t2.check_discounted_value_bound(inst, gamma, 4)
    assert val.ok, val.witness
    assert val.numbers["gap"] <= val.numbers["sharp_bound"] + 1e-9


@settings(max_examples=30)
@given(st.integers(2, 4), st.integers(2, 4), st.data())
def test_contraction_lemma(n, m, data):
    """One filter step from p and from a full-support q contracts by rho in expected TV."""
    T = data.draw(stochastic_matrices(n, n, exact=True))
    Z = data.draw(stochastic_matrices(n, m, exact=True))
    p = data.draw(probability_vectors(n, exact=True))
    q = data.draw(probability_vectors(n, exact=True, positive=True))
    res = t2.check_contraction(p, q, T, Z)
    assert res.ok, res.witness


def test_check_fails_with_witness_when_rho_is_understated():
    """With rho replaced by 0 the recursion is false on a sticky noisy HMM, and the check
    returns the failing step and both sides as its witness."""
    T = _obj([[F(9, 10), F(1, 10)], [F(1, 10), F(9, 10)]])
    Z = _obj([[F(3, 4), F(1, 4)], [F(1, 4), F(3, 4)]])
    inst = FilterInstance([F(1, 2), F(1, 2)], T, Z, _obj([[1], [1]]))
    assert t2.check_recursion(inst, 3).ok
    bad = t2.check_recursion(inst, 3, rho=0)
    assert not bad.ok
    first = bad.witness["first"]
    assert first["t"] == 2 and first["lhs"] == F(3, 20) and first["rhs"] == 0
    assert bad.witness["instance"]["transition"][0] == ["9/10", "1/10"]


def test_value_bound_refuses_void_settings():
    """gamma * rho >= 1 (or no reward) raises ValueError instead of checking a void bound."""
    eye = _obj([[1, 0], [0, 1]])
    inst = FilterInstance([F(1, 2), F(1, 2)], eye, eye, _obj([[1], [1]]), reward=eye)
    with pytest.raises(ValueError, match="gamma"):
        t2.check_discounted_value_bound(inst, F(3, 4), 2)  # rho = 2
    with pytest.raises(ValueError, match="no reward"):
        t2.check_discounted_value_bound(FilterInstance([F(1), F(0)], eye, eye, eye), 0.1)


def test_lower_bound_family():
    """The flag's exact loss is within [(1-1/e)/8, 1/2] x min(eps H^2, H) for H in 2..64 and
    eps in {1/10, 1/100}: quadratic until eps H ~ 1 (the eps = 1/100 rows), linear after (the
    eps = 1/10 rows past H = 10)."""
    res = t2.check_lower_bound(("1/10", "1/100"), (2, 3, 4, 8, 16, 32, 64))
    assert res.ok, res.witness
    assert res.numbers["min_ratio"] >= t2.LOWER_CONSTANT


@pytest.mark.slow
def test_lower_bound_family_full_grid():
    """Slow: the same two-sided bound at eps = 1/1000 too and horizons up to 256."""
    res = t2.check_lower_bound()
    assert res.ok, res.witness


def test_shape_check_detects_a_flat_flag():
    """check_table_shape fails (with a witness) when the flag's exponent is not far above 1."""
    from enumerate.sweep_t2 import T2Row

    def row(fam, rho, k):
        return T2Row(fam, {}, F(rho), k, (8, 128), 0.0, 5, True, 0.0, None, None)

    rows = [
        row("healing", "1/5", 1.02),
        row("healing", "19/10", 1.5),
        row("chain", "3/2", 1.05),
        row("flag", 2, 1.2),
    ]
    res = t2.check_table_shape(rows)
    assert not res.ok and res.witness["failures"]


def _run(argv):
    parser = argparse.ArgumentParser()
    t2.configure_cli(parser)
    return t2.run_cli(parser.parse_args(argv))


def test_cli_json(capsys):
    """`ratebound theory t2 --json` prints rows with family, params, rho, exponent, h_range."""
    assert _run(["--json", "--h-min", "8", "--h-max", "32"]) == 0
    rows = json.loads(capsys.readouterr().out)["rows"]
    assert [r["family"] for r in rows].count("healing") == 6 and len(rows) == 11
    for r in rows:
        assert {"family", "params", "rho", "exponent", "h_range"} <= set(r)
        assert r["h_range"] == [8, 32]
    assert rows[-1]["family"] == "flag" and rows[-1]["rho"] == 2.0


def test_cli_table_shows_paper_column(capsys):
    """Without --json the table prints our exponents beside the paper's."""
    _run(["--h-min", "8", "--h-max", "32"])
    out = capsys.readouterr().out
    assert "paper exp" in out and "2.013" in out and "healing" in out and "chain" in out


@pytest.mark.slow
@settings(max_examples=300)
@given(
    filter_instances(
        exact=False, max_states=3, max_observations=3, max_messages=3, with_reward=True
    )
)
def test_recursion_many_random_hmms(inst):
    """Slow: the recursion on 300 random HMMs up to t = 5."""
    res = t2.check_recursion(inst, 5)
    assert res.ok, res.witness
