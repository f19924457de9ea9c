"""Writes notebooks/t3_identifiability.ipynb (unexecuted) with nbformat.

Run from the repository root: ``.venv/bin/python notebooks/build_t3_identifiability.py``.
The test suite executes the notebook (tests/notebooks/test_t3_identifiability.py).
"""

from __future__ import annotations

from _builder import write

CELLS = [
    (
        "md",
        """# T3 identifiability, exactly

T3.1 says that under a binding rate (A3), task diversity (A4) and reward genericity (A9) the
optimal protocols form a single orbit of the context-adapted relabeling group Ĝ. Because this is
a claim about the argmax set of a finite problem, everything below is *computed* by exhaustive
enumeration with exact rational arithmetic — one protocol per Ĝ-orbit, generated directly
(`enumerate.protocols.enumerate_representatives`).

The family (`enumerate.family_t3.PairedTargets`): four equally likely targets in two fixed
pairs, a K-symbol channel, reward 1 for a hit and a near-miss credit c = 9/10 (ten-ring
scoring) for the other target of the same pair. The paper's numbers appear only as a labelled
reference column.""",
    ),
    (
        "code",
        """from fractions import Fraction

import matplotlib.pyplot as plt

from enumerate import family_t3, sweep_t3
from proofs_checks import assumptions, t3

rows = sweep_t3.identifiability_table((2, 3, 4))
print(f"{'K':>2} {'bits':>6} {'R<R0':>5} {'V* (ours)':>10} {'paper':>7} {'orbits':>6} "
      f"{'paper':>5} {'ident.':>6} {'margin':>7}")
for r in rows:
    p = t3.PAPER_TABLE[r.K]
    print(f"{r.K:>2} {r.bits:>6.3f} {str(r.binding):>5} {str(r.value):>10} {p['value']:>7} "
          f"{r.orbits:>6} {p['orbits']:>5} {str(r.identifiable):>6} {str(r.margin):>7}")""",
    ),
    (
        "md",
        """## Rate sweep

Identifiability along the alphabet size K = 1..6. The rate binds below R0 = 2 bits (K0 = 4, where
the optimum first reaches the full-information envelope). At K = 3 the rate still binds, yet
the optimum splits into two orbits — resolve pair A or resolve pair B — which tie by symmetry:
an A9 violation. Identifiability is therefore non-monotone in the rate.""",
    ),
    (
        "code",
        """def paired(k):
    return family_t3.PairedTargets(k).game()


rate_rows = sweep_t3.rate_sweep(paired, ks=range(1, 7))
bits = [r.bits for r in rate_rows]
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
axes[0].plot(bits, [float(r.value) for r in rate_rows], "o-", label="V*(R)")
axes[0].axhline(float(rate_rows[0].envelope), color="gray", ls="--", label="envelope")
axes[0].axvline(rate_rows[0].r0_bits, color="red", ls=":", label="R0")
axes[0].set_xlabel("rate log2 K (bits)")
axes[0].set_ylabel("V*")
axes[0].legend()
axes[1].bar([str(r.K) for r in rate_rows], [r.orbits for r in rate_rows],
            color=["tab:green" if r.identifiable else "tab:red" for r in rate_rows])
axes[1].set_xlabel("K")
axes[1].set_ylabel("optimal Ĝ-orbits")
axes[1].set_title("identifiable (green) / not (red)")
fig.tight_layout()
print("identifiable along K:", [r.identifiable for r in rate_rows],
      "non-monotone:", sweep_t3.is_non_monotone([r.identifiable for r in rate_rows]))""",
    ),
    (
        "md",
        """## Task-weight sweep

A task family of two mirror-image tasks: task A resolves pair A finely (near-miss credit 1/2
there, 9/10 in pair B), task B the reverse. The team optimises the mixture with weight w on
task A. At K = 3 the optimum resolves the pair with the smaller credit — uniquely, except at the
symmetric mixture w = 1/2, where the two choices tie and identifiability fails. At K = 2 the
pair partition is optimal at every weight.""",
    ),
    (
        "code",
        """weights = [Fraction(i, 16) for i in range(17)]
sweep = sweep_t3.task_weight_sweep(weights, ks=(2, 3))
fig, axes = plt.subplots(1, 2, figsize=(10, 3.5))
for k, style in ((2, "s-"), (3, "o-")):
    axes[0].plot([float(w) for w in weights], [float(r.value) for r in sweep[k]], style,
                 label=f"K={k}")
    axes[1].plot([float(w) for w in weights], [r.orbits for r in sweep[k]], style, label=f"K={k}")
axes[0].set_xlabel("task weight w")
axes[0].set_ylabel("V*")
axes[0].legend()
axes[1].set_xlabel("task weight w")
axes[1].set_ylabel("optimal Ĝ-orbits")
axes[1].legend()
fig.tight_layout()
flags = [r.identifiable for r in sweep[3]]
print("K=3 fails at w =", [str(r.parameter) for r in sweep[3] if not r.identifiable],
      "| non-monotone:", sweep_t3.is_non_monotone(flags))""",
    ),
    (
        "md",
        """## The credit does not decide the verdicts; a generic perturbation does

The table's V* at K = 2 is (1 + c)/2, so the credit c fixes that one number; the orbit counts
(1, 2, 1) are the same for every c in (0, 1). Perturbing all sixteen rewards by a small generic
amount, by contrast, breaks the K = 3 tie: one optimal orbit again.""",
    ),
    (
        "code",
        """print({str(c): [r.orbits for r in rows] for c, rows in sweep_t3.credit_sweep().items()})
from enumerate.protocols import optimal_set
base = family_t3.PairedTargets(3).game()
scales = [Fraction(0)] + [Fraction(1, 10**j) for j in range(1, 6)]
print("scale -> orbits (seed 0..4):")
for s in scales:
    print(f"  {str(s):>8}", [optimal_set(family_t3.perturb_rewards(base, s, seed)).n_orbits
                              for seed in range(5)])""",
    ),
    (
        "md",
        """## Why the group must be Ĝ

Two rounds of the paired-target task over a binary channel; the receiver sees all messages.
The optimal set is one semantic protocol, but which symbol means "pair A" may be chosen
separately at each of the three public histories: 8 optimal protocols, a single Ĝ-orbit, and
four orbits of the constant group G.""",
    ),
    (
        "code",
        """for recall in (False, True):
    print(sweep_t3.sequential_orbits(2, 2, recall=recall))
a9 = assumptions.a9_load_bearing()
print("A9 load-bearing:", a9.holds)""",
    ),
]


if __name__ == "__main__":
    write(CELLS, "t3_identifiability.ipynb")
