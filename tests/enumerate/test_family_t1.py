"""Tests of enumerate.family_t1: the T1 family's construction and its computed numbers."""

from __future__ import annotations

import math

import pytest

from enumerate import family_t1
from theory.sufficiency import receiver_facing_statistic


def test_default_family_numbers():
    """At the matched rate R0 = H(class) = 1 bit the optimum reaches the envelope 1.0, silence
    is the safe value 0.8, the reconstruction code is strictly between them, and recovering the
    optimum by reconstruction needs the state entropy, 2 bits (twice the rate)."""
    res = family_t1.evaluate()
    assert res.rate == pytest.approx(1.0, abs=1e-9)
    assert res.optimal_value == pytest.approx(1.0, abs=1e-9)
    assert res.silent_value == pytest.approx(0.8, abs=1e-12)
    assert res.silent_value < res.reconstruction_value < res.optimal_value - 1e-3
    assert 0 < res.waste_fraction < 1
    assert res.psi_entropy == pytest.approx(res.zero_loss_rate, abs=1e-9)
    assert res.state_entropy == pytest.approx(2.0, abs=1e-12)
    assert res.recover_rate == pytest.approx(res.state_entropy, abs=1e-3)
    assert res.recover_rate <= res.state_entropy + 1e-9


def test_waste_fraction_definition():
    """waste = (V* - V_rec) / (V* - V_silent), recomputed from the reported values."""
    res = family_t1.evaluate(family_t1.T1Params(n_nuisance=3), recover=False)
    expect = (res.optimal_value - res.reconstruction_value) / (res.optimal_value - res.silent_value)
    assert res.waste_fraction == pytest.approx(expect, abs=1e-12)
    assert math.isnan(res.recover_rate)


def test_psi_is_the_class():
    """The receiver-facing statistic of the family is the class, whatever the nuisance size."""
    prob = family_t1.build(family_t1.T1Params(n_nuisance=3))
    assert receiver_facing_statistic(prob).tolist() == [[0, 0, 0, 1, 1, 1]]


def test_no_nuisance_no_waste():
    """With n_nuisance = 1 the state is the class: reconstructing it is optimal."""
    res = family_t1.evaluate(family_t1.T1Params(n_nuisance=1), recover=False)
    assert res.waste_fraction == pytest.approx(0.0, abs=1e-9)


def test_summary_keys_and_paper_reference():
    """The summary has exactly the CLI's keys and carries the computed values; the paper's
    numbers stay a reference beside them: the one disclosed scale choice (the silent value
    0.80) agrees with the paper, while the reconstruction value and the waste fraction are the
    construction's own (0.874 and 0.631, not the paper's 0.9064 and 0.47)."""
    res = family_t1.evaluate(recover=False)
    summary = res.summary()
    assert list(summary) == [
        "family",
        "rate",
        "optimal_value",
        "silent_value",
        "reconstruction_value",
        "waste_fraction",
        "recover_rate",
    ]
    for key in ("rate", "optimal_value", "silent_value", "reconstruction_value", "waste_fraction"):
        assert summary[key] == getattr(res, key), key
    paper = family_t1.PAPER_T1
    assert summary["silent_value"] == pytest.approx(paper["silent_value"], abs=1e-12)
    assert summary["optimal_value"] == pytest.approx(paper["optimal_value"], abs=1e-9)
    assert summary["reconstruction_value"] == pytest.approx(0.8738, abs=1e-4)
    assert abs(summary["reconstruction_value"] - paper["reconstruction_value"]) > 0.01
    assert summary["waste_fraction"] == pytest.approx(0.6310, abs=1e-4)


@pytest.mark.parametrize(
    "kwargs", [{"n_nuisance": 0}, {"class_prior": 1.0}, {"safe_value": 1.0}, {"rate": -1.0}]
)
def test_bad_parameters_raise(kwargs):
    """Out-of-range parameters are rejected with a clear error."""
    with pytest.raises(ValueError):
        family_t1.T1Params(**kwargs)
