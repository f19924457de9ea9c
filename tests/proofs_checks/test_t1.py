"""Tests of proofs_checks.t1: the three T1 checks and the ``ratebound theory t1`` command."""

from __future__ import annotations

import argparse
import json

import numpy as np
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from enumerate import family_t1
from proofs_checks import t1
from theory.rate_distortion import zero_loss_rate
from theory.rd_strategies import codes, decision_problems


@settings(max_examples=25)
@given(data=decision_problems().flatmap(lambda p: codes(p).map(lambda c: (p, c))))
def test_garbling_check_holds_on_random_families(data):
    """Check (1) passes on random families and codes, with a strict drop whenever
    I(H; M | Psi, U) > 0."""
    prob, mu = data
    res = t1.check_garbling(prob, mu)
    assert res.ok, res.witness
    n = res.numbers
    if n["psi_conditional_information"] > 1e-9:
        assert n["cost_after"] < n["cost_before"]


def test_garbling_over_a_coarser_partition_than_psi_loses_value():
    """Psi is the right partition: garbling over one atom for all states loses value, which is
    what check (1) would flag."""
    prob = family_t1.build()
    bad = np.zeros((1, 4), dtype=int)  # one atom for everything
    from theory.sufficiency import garble

    mu = np.eye(4)[None]
    g = garble(prob, mu, bad)
    assert prob.code_value(g) < prob.code_value(mu)


@settings(max_examples=4)
@given(
    prob=decision_problems(max_contexts=1, max_states=3, max_observations=1), t=st.floats(0.3, 0.7)
)
def test_optimum_is_a_function_of_psi(prob, t):
    """Check (2): at a certified optimum with positive multiplier, I(X; M | Psi, U) is within
    the certified tolerance of 0."""
    r0 = zero_loss_rate(prob).value
    assume(r0 > 0.1)
    res = t1.check_optimum_sufficiency(prob, t * r0, tol=1e-9)
    assume(res.numbers["multiplier"] > 1e-6)
    assert res.ok, res.numbers
    cl = t1.check_optimum_sufficiency(prob, t * r0, method="clarabel", tol=1e-6)
    assert cl.ok, cl.numbers


def test_reconstruction_is_strictly_suboptimal_on_the_family():
    """Check (3), T1.C, on the default T1 family at its matched rate, and its garble frees
    rate at the same value."""
    prob = family_t1.build()
    res = t1.check_reconstruction_suboptimal(prob, 1.0)
    assert res.ok
    n = res.numbers
    assert n["garbled_reconstruction_cost"] < n["reconstruction_cost"] - 0.1
    assert abs(n["garbled_reconstruction_value"] - n["reconstruction_value"]) < 1e-12


def test_reconstruction_check_fails_without_a_nuisance():
    """With no nuisance the reconstruction code is optimal and check (3) reports a witness."""
    prob = family_t1.build(family_t1.T1Params(n_nuisance=1))
    res = t1.check_reconstruction_suboptimal(prob, 1.0)
    assert not res.ok and res.witness is not None


def _args(**kw):
    parser = argparse.ArgumentParser()
    t1.configure_cli(parser)
    argv = []
    for k, v in kw.items():
        argv += [f"--{k.replace('_', '-')}"] + ([] if v is True else [str(v)])
    return parser.parse_args(argv)


def test_cli_json(capsys):
    """``ratebound theory t1 --json`` prints the seven summary keys with our numbers."""
    assert t1.run_cli(_args(json=True)) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {
        "family",
        "rate",
        "optimal_value",
        "silent_value",
        "reconstruction_value",
        "waste_fraction",
        "recover_rate",
    }
    assert abs(out["optimal_value"] - 1.0) < 1e-9
    assert out["reconstruction_value"] < out["optimal_value"]


def test_cli_table_shows_paper_beside_ours(capsys):
    """Without --json the table has an 'ours' and a 'paper' column."""
    assert t1.run_cli(_args()) == 0
    out = capsys.readouterr().out
    assert "ours" in out and "paper" in out and "0.9064" in out
