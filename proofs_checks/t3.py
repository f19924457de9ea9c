r"""T3 (identifiability), checked exactly by enumeration; ``ratebound theory t3 [--json]``.

T3.1 is a claim about the argmax set of a finite problem, so every number here is computed by
exhaustive enumeration with exact rational arithmetic (``enumerate.protocols``), never
estimated. The checks:

* :func:`check_orbit_invariance` — every relabeling of every enumerated protocol has that
  protocol's value (G and Ĝ acting on the tree of public histories; for one-step games every
  element of S_K, applied through :mod:`theory.protocol` and valued by an independent
  evaluator).
* :func:`check_identifiability` — the optimal set is a single Ĝ-orbit (and how many G-orbits
  it splits into), cross-checked between brute force and orbit representatives.
* :func:`check_margin` — the identifiability margin η > 0.
* :func:`check_parity` — the hand-computed values of the parity family, mechanically.
* :func:`check_sequential` — the sequential family: one Ĝ-orbit, several G-orbits.

Each returns a :class:`Check` with its numbers and, on failure, a witness. The paper's table
appears only as a labelled reference column (:data:`PAPER_TABLE`) beside our values.
"""

from __future__ import annotations

import argparse
import itertools
import json
from fractions import Fraction

import numpy as np

from enumerate import family_t3, sweep_t3
from enumerate.protocols import (
    TreeGame,
    canonical_g,
    enumerate_trimmed,
    ghat_orbit,
    optimal_set,
    random_tree_relabeling,
    relabel_tree,
    relabel_tree_constant,
    semantic_tree,
    to_protocol,
    tree_value,
)
from enumerate.signalling import protocol_value
from proofs_checks.result import Check
from theory.protocol import group_elements, relabel_protocol

__all__ = [
    "PAPER_TABLE",
    "Check",
    "check_identifiability",
    "check_margin",
    "check_orbit_invariance",
    "check_parity",
    "check_sequential",
    "configure_cli",
    "run_cli",
    "t3_report",
]

#: the paper's identifiability table, a reference column only (never an output of ours)
PAPER_TABLE = {
    2: {"bits": "1.000", "binding": "yes", "value": "0.9500", "orbits": 1, "identifiable": "yes"},
    3: {"bits": "1.585", "binding": "yes", "value": "0.9750", "orbits": 2, "identifiable": "no"},
    4: {"bits": "2.000", "binding": "no (=R0)", "value": "1.0000", "orbits": 1,
        "identifiable": "yes"},
}  # fmt: skip


def _one_step_arrays(game: TreeGame):
    prior = np.array([list(game.prob)], dtype=object)
    reward = np.array([[list(row) for row in game.reward[0]]], dtype=object)
    return prior, reward


def check_orbit_invariance(
    game: TreeGame,
    n_random: int = 3,
    seed: int = 0,
    limit: int | None = None,
    one_step_values: bool = True,
) -> Check:
    """Every relabeling of every enumerated protocol has that protocol's value.

    The enumeration's incremental value is compared with a direct recomputation
    (:func:`tree_value`). One-step games: all K! relabelings of each protocol, applied with
    :func:`theory.protocol.relabel_protocol` (the shared action, not the tree code), and with
    ``one_step_values`` every protocol is also valued by :mod:`enumerate.signalling` (an
    independent evaluator on ``theory.protocol`` objects). Sequential games: every constant
    relabeling (G) and ``n_random`` random elements of Ĝ per protocol. ``limit`` caps the
    protocols checked (None: all).
    """
    rng = np.random.default_rng(seed)
    k = game.n_messages
    if one_step_values and game.horizon == 1:
        # the independent evaluator, on every protocol (exact, slower)
        prior, reward = _one_step_arrays(game)
        for value, node in enumerate_trimmed(game):
            v = protocol_value(prior, reward, to_protocol(game, node))
            if v != value:
                return Check(
                    "orbit invariance",
                    False,
                    {"checked": 0},
                    {"protocol": node, "enumerated": value, "signalling_value": v},
                )
    checked = 0
    relabelings = 0
    one_step = game.horizon == 1
    if one_step:
        elements = list(group_elements(1, k, "Ghat"))
    perms = list(itertools.permutations(range(k)))
    for value, node in enumerate_trimmed(game):
        direct = tree_value(game, node)
        if direct != value:
            return Check(
                "orbit invariance",
                False,
                {"checked": checked},
                {"protocol": node, "enumerated": value, "recomputed": direct},
            )
        if one_step:
            p = to_protocol(game, node, exact=False)
            for g in elements:
                image = (tuple(int(m) for m in relabel_protocol(p, g).table[0]), ())
                v = tree_value(game, image)
                relabelings += 1
                if v != value:
                    return Check(
                        "orbit invariance",
                        False,
                        {"checked": checked},
                        {"protocol": node, "relabeling": g, "value": value, "relabeled": v},
                    )
        else:
            images = [relabel_tree_constant(node, perm) for perm in perms]
            for _ in range(n_random):
                g = random_tree_relabeling(rng, node, k, "Ghat")
                images.append(relabel_tree(node, g, k))
            for image in images:
                v = tree_value(game, image)
                relabelings += 1
                if v != value:
                    return Check(
                        "orbit invariance",
                        False,
                        {"checked": checked},
                        {"protocol": node, "image": image, "value": value, "relabeled": v},
                    )
        checked += 1
        if limit is not None and checked >= limit:
            break
    return Check("orbit invariance", True, {"protocols": checked, "relabelings": relabelings}, None)


def check_identifiability(game: TreeGame, cross_check: bool = True, max_members: int = 10**5):
    """The optimal set is one Ĝ-orbit. Numbers: V*, Ĝ- and G-orbit counts, the optimal
    semantic protocols; with ``cross_check`` the brute-force optimal set, canonicalised, must
    equal the representative enumeration's. Witness on failure: two optimal protocols with
    different semantics."""
    k = game.n_messages
    opt = optimal_set(game, "representatives")
    numbers: dict = {
        "value": opt.value,
        "orbits_Ghat": opt.n_orbits,
        "semantics": [semantic_tree(game, r) for r in opt.representatives],
        "margin": opt.margin,
    }
    members = [m for rep in opt.representatives for m in ghat_orbit(rep, k)][: max_members + 1]
    if len(members) <= max_members:
        numbers["optimal_protocols"] = len(members)
        numbers["orbits_G"] = len({canonical_g(m, k) for m in members})
    if cross_check:
        brute = optimal_set(game, "brute")
        agree = brute.value == opt.value and brute.representatives == opt.representatives
        numbers["brute_force_agrees"] = agree
        if "optimal_protocols" in numbers:
            agree = agree and brute.n_optimal_enumerated == numbers["optimal_protocols"]
            numbers["brute_force_agrees"] = agree
        if not agree:
            return Check(
                "identifiability",
                False,
                numbers,
                {"brute": brute.representatives, "representatives": opt.representatives},
            )
    ok = opt.n_orbits == 1
    witness = None
    if not ok:
        a, b = opt.representatives[:2]
        witness = {
            "protocols": (a, b),
            "semantics": (semantic_tree(game, a), semantic_tree(game, b)),
            "value": opt.value,
        }
    return Check("identifiability", ok, numbers, witness)


def check_margin(game: TreeGame) -> Check:
    """η = V* − (best other semantic protocol) > 0; witness: a rival reaching V* − η."""
    opt = optimal_set(game)
    eta = opt.margin
    ok = eta is not None and eta > 0
    witness = None
    if not ok:
        witness = {"value": opt.value, "rivals": opt.representatives[1:] or None}
    return Check(
        "margin", ok, {"eta": eta, "value": opt.value, "runner_up": opt.runner_up}, witness
    )


def check_parity(cases: dict | None = None) -> Check:
    """Reproduce every hand-computed value of the parity family by enumeration."""
    cases = family_t3.PARITY_HAND_VALUES if cases is None else cases
    mismatches = []
    computed = {}
    for (n, k), hand in cases.items():
        fam = family_t3.Parity(n, k)
        game = fam.game()
        opt = optimal_set(game)
        members = sum(len(ghat_orbit(r, k)) for r in opt.representatives)
        literal = max(family_t3.literal_protocol_values(fam))
        got = (opt.value, members, opt.n_orbits, literal, opt.value - literal)
        computed[(n, k)] = got
        if got != hand:
            mismatches.append({"case": (n, k), "hand": hand, "computed": got})
    return Check("parity hand values", not mismatches, {"cases": computed}, mismatches or None)


def check_sequential(horizon: int = 2, n_messages: int = 2, recall: bool = True) -> Check:
    """The sequential family: a single Ĝ-orbit of optima that splits into several G-orbits."""
    numbers = sweep_t3.sequential_orbits(horizon, n_messages, recall)
    ok = numbers["orbits_Ghat"] == 1 and numbers["orbits_G"] > 1
    return Check("G vs Ghat", ok, numbers, None if ok else numbers)


def _fmt(x) -> str:
    if x is None:
        return "-"
    if isinstance(x, Fraction):
        return str(x)
    return str(x)


def t3_report() -> dict:
    """Everything ``ratebound theory t3`` prints (exact values kept as Fractions)."""
    rows = sweep_t3.identifiability_table((2, 3, 4))
    sequential = sweep_t3.sequential_orbits(2, 2, recall=True)
    return {"rows": rows, "sequential": sequential}


def configure_cli(parser: argparse.ArgumentParser) -> None:
    parser.description = (
        "T3: the identifiability table of the paired-target family and the G vs Ĝ orbit "
        "counts of the sequential family, computed exactly by enumeration."
    )
    parser.add_argument("--json", action="store_true", help="print the JSON summary only")
    parser.add_argument(
        "--checks",
        action="store_true",
        help="also run orbit invariance, margins, the parity hand values and the A9 sweeps",
    )


def run_cli(args: argparse.Namespace) -> int:
    report = t3_report()
    rows = report["rows"]
    seq = report["sequential"]
    if args.json:
        out = {
            "rows": [
                {
                    "K": r.K,
                    "bits": r.bits,
                    "binding": r.binding,
                    "value": float(r.value),
                    "orbits": r.orbits,
                    "identifiable": r.identifiable,
                }
                for r in rows
            ],
            "sequential": {"orbits_G": seq["orbits_G"], "orbits_Ghat": seq["orbits_Ghat"]},
        }
        print(json.dumps(out))
        return 0
    r0 = rows[0].r0_bits
    print(
        "T3 identifiability: paired targets (4 targets in 2 pairs, near-miss credit "
        f"{family_t3.NEAR_MISS_CREDIT}), R0 = {r0:.3f} bits; ours computed exactly, paper for "
        "reference"
    )
    header = (
        f"{'K':>2}  {'bits':>5}  {'R<R0? ours':>10}  {'paper':>9}  {'V* ours':>16}  "
        f"{'paper':>6}  {'#orbits ours':>12}  {'paper':>5}  {'ident. ours':>11}  {'paper':>5}  "
        f"{'margin':>6}"
    )
    print(header)
    print("-" * len(header))
    for r in rows:
        p = PAPER_TABLE.get(r.K, {})
        value = f"{r.value} = {float(r.value):.4f}"
        print(
            f"{r.K:>2}  {r.bits:>5.3f}  {'yes' if r.binding else 'no':>10}  "
            f"{p.get('binding', '-'):>9}  {value:>16}  {p.get('value', '-'):>6}  "
            f"{r.orbits:>12}  {p.get('orbits', '-'):>5}  "
            f"{'yes' if r.identifiable else 'no':>11}  {p.get('identifiable', '-'):>5}  "
            f"{_fmt(r.margin):>6}"
        )
    print()
    print(
        f"Sequential paired targets (H = {seq['horizon']}, K = {seq['K']}, sender with recall): "
        f"V* = {seq['value']}, {seq['optimal_protocols']} optimal protocols = "
        f"{seq['orbits_Ghat']} Ĝ-orbit(s), {seq['orbits_G']} G-orbits (the paper gives no count)"
    )
    if getattr(args, "checks", False):
        from proofs_checks import assumptions

        print()
        for k in (2, 3, 4):
            game = family_t3.PairedTargets(k).game()
            inv = check_orbit_invariance(game)
            ide = check_identifiability(game)
            print(
                f"K={k}: orbit invariance {'ok' if inv.ok else 'FAILED'} "
                f"({inv.numbers.get('protocols')} protocols, "
                f"{inv.numbers.get('relabelings')} relabelings); brute force agrees: "
                f"{ide.numbers.get('brute_force_agrees')}; margin η = {_fmt(ide.numbers['margin'])}"
            )
        seq_game = family_t3.SequentialPairedTargets(2, 2, recall=False).game()
        inv = check_orbit_invariance(seq_game)
        print(
            f"sequential (memoryless sender): orbit invariance "
            f"{'ok' if inv.ok else 'FAILED'} ({inv.numbers.get('protocols')} protocols)"
        )
        par = check_parity()
        print(f"parity hand values reproduced: {par.ok}")
        a9 = assumptions.a9_load_bearing()
        n = a9.numbers
        print(
            f"A9 load-bearing: {a9.holds}; K=3 binding "
            f"{n['k3_binding']}, A9 {n['k3_a9']}, orbits {n['k3_orbits']}; generic "
            f"perturbations -> orbits {[p['orbits'] for p in n['perturbed']]}; identifiable "
            f"along K={n['rate_K']}: {n['rate_identifiable']}; along task weight "
            f"{[str(w) for w in n['weights']]}: {n['weight_identifiable']}"
        )
    return 0
