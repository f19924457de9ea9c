"""Tests of proofs_checks/t3.py: the T3 checks, their witnesses, and ``ratebound theory t3``."""

from __future__ import annotations

import argparse
import json
from fractions import Fraction

import pytest

import proofs_checks.t3 as t3
from empirics.cli import main as ratebound_main
from enumerate.family_t3 import PARITY_HAND_VALUES, PairedTargets, SequentialPairedTargets


@pytest.mark.parametrize("k", [2, 3, 4])
def test_orbit_invariance_on_the_table_family(k):
    """Every one of the K! relabelings of every one of the K^4 protocols keeps its value."""
    check = t3.check_orbit_invariance(PairedTargets(k).game())
    assert check.ok and check.witness is None
    assert check.numbers["protocols"] == k**4
    assert check.numbers["relabelings"] == k**4 * {2: 2, 3: 6, 4: 24}[k]


def test_orbit_invariance_on_the_sequential_family():
    """Constant and random per-history relabelings of every H = 2 protocol keep its value."""
    check = t3.check_orbit_invariance(SequentialPairedTargets(2, 2).game(), n_random=1)
    assert check.ok and check.numbers["protocols"] == 3616


def test_orbit_invariance_reports_a_witness_when_values_are_not_invariant(monkeypatch):
    """With an evaluator that reads the labels (not invariant), the check fails with a witness
    naming the protocol, the relabeled image and both values."""
    real = t3.tree_value

    def label_reading(game, node):
        return real(game, node) + Fraction(node[1][0][0][0] if node[1] and node[1][0] else 0)

    monkeypatch.setattr(t3, "tree_value", label_reading)
    check = t3.check_orbit_invariance(SequentialPairedTargets(2, 2).game(), n_random=1)
    assert not check.ok
    assert check.witness is not None and {"protocol", "value"} <= set(check.witness)


def test_identifiability_table_checks():
    """K = 2 and 4: identifiable, brute force agrees; K = 3 fails with the two mirror
    partitions as witness."""
    for k in (2, 4):
        check = t3.check_identifiability(PairedTargets(k).game())
        assert check.ok and check.numbers["brute_force_agrees"]
        assert check.numbers["orbits_Ghat"] == check.numbers["orbits_G"] == 1
    bad = t3.check_identifiability(PairedTargets(3).game())
    assert not bad.ok and bad.numbers["brute_force_agrees"]
    assert bad.numbers["optimal_protocols"] == 12
    assert set(bad.witness["semantics"]) == {
        (((), ((0,), (1,), (2, 3))),),
        (((), ((0, 1), (2,), (3,))),),
    }


def test_margin():
    """η = 9/40 at K = 2; η = 0 at K = 3 (the margin check fails there, with the rival orbit)."""
    ok = t3.check_margin(PairedTargets(2).game())
    assert ok.ok and ok.numbers["eta"] == Fraction(9, 40)
    bad = t3.check_margin(PairedTargets(3).game())
    assert not bad.ok and bad.numbers["eta"] == 0 and bad.witness["rivals"]


def test_parity_check_and_its_failure():
    """The parity hand values are reproduced; a wrong hand value is reported as a mismatch."""
    assert t3.check_parity().ok
    wrong = dict(PARITY_HAND_VALUES)
    wrong[(2, 2)] = (Fraction(1), 3, 1, Fraction(1, 2), Fraction(1, 2))
    check = t3.check_parity({(2, 2): wrong[(2, 2)]})
    assert not check.ok and check.witness[0]["case"] == (2, 2)


def test_sequential_check():
    """One Ĝ-orbit, four G-orbits at H = 2, K = 2 (sender with recall)."""
    check = t3.check_sequential()
    assert check.ok
    assert (check.numbers["orbits_Ghat"], check.numbers["orbits_G"]) == (1, 4)


def test_cli_json_shape(capsys):
    """``ratebound theory t3 --json`` prints exactly the issue's shape with our values."""
    assert ratebound_main(["theory", "t3", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert set(out) == {"rows", "sequential"}
    assert [set(r) for r in out["rows"]] == [
        {"K", "bits", "binding", "value", "orbits", "identifiable"}
    ] * 3
    assert [
        (r["K"], r["binding"], r["value"], r["orbits"], r["identifiable"]) for r in out["rows"]
    ] == [
        (2, True, 0.95, 1, True),
        (3, True, 0.975, 2, False),
        (4, False, 1.0, 1, True),
    ]
    assert out["rows"][0]["bits"] == 1.0
    assert out["sequential"] == {"orbits_G": 4, "orbits_Ghat": 1}


def test_cli_readable_table(capsys):
    """Without --json a table with our exact values beside the paper's columns is printed."""
    parser = argparse.ArgumentParser()
    t3.configure_cli(parser)
    assert t3.run_cli(parser.parse_args([])) == 0
    text = capsys.readouterr().out
    assert "paper" in text and "39/40 = 0.9750" in text and "4 G-orbits" in text


@pytest.mark.slow
def test_sequential_recall_brute_force_cross_check():
    """Exhaustive: on the perfect-recall sequential family (about 10^6 trimmed protocols) the
    brute-force optimal set equals the representatives'; the first 5·10^4 enumerated protocols
    keep their value under both elements of G and a random element of Ĝ."""
    game = SequentialPairedTargets(2, 2, recall=True).game()
    check = t3.check_identifiability(game)
    assert check.ok and check.numbers["brute_force_agrees"]
    assert (check.numbers["orbits_Ghat"], check.numbers["orbits_G"]) == (1, 4)
    inv = t3.check_orbit_invariance(game, n_random=1, limit=5 * 10**4)
    assert inv.ok and inv.numbers["protocols"] == 5 * 10**4
