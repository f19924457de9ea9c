"""Every named finite family, in one namespace.

The constructors live beside the theorem they serve; this module gathers them so a notebook
can write ``from enumerate import families`` and find all of them:

========================  ==========================================================  =====
family                    what it is                                                  for
========================  ==========================================================  =====
``t1_family``             class x nuisance source, a safe action (``T1Params``)        T1
``healing(lam)``          absorbing failure flag repairing w.p. lam; rho = 2(1 - lam)  T2
``flag()``                ``healing`` at lam = 0 (never repairs); rho = 2              T2
``chain(lam, eta)``       teleporting target, sender view erased w.p. eta              T2
``PairedTargets(K)``      four targets in two pairs, near-miss credit (the T3 table)   T3
``SequentialPairedTargets``  the same over H rounds: one G-hat orbit, many G orbits    T3
``Parity(n, K)``          parity of n fair bits (the interpretability-tax family)      T3
``random_hmm``            hypothesis strategy for random filters with per-step codes   T2
========================  ==========================================================  =====
"""

from __future__ import annotations

from enumerate.family_t1 import T1Params
from enumerate.family_t1 import build as t1_family
from enumerate.family_t2 import chain, flag, healing
from enumerate.family_t3 import PairedTargets, Parity, SequentialPairedTargets, mirrored_tasks
from theory.hmm_strategies import filter_instances as random_hmm

__all__ = [
    "Parity",
    "PairedTargets",
    "SequentialPairedTargets",
    "T1Params",
    "chain",
    "flag",
    "healing",
    "mirrored_tasks",
    "random_hmm",
    "t1_family",
]
