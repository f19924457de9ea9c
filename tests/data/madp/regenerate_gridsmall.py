"""Write ``GridSmall.dpomdp`` from the problem's definition (run from the repository root).

MADP's ``problems/GridSmall.dpomdp`` (meeting in a 2x2 grid) lists its transitions as the
products of two independent per-agent moves: an agent at cell p = 2 * row + col that moves in
a direction goes there with probability 0.6, in each of the three other directions with 0.1,
and stays with 0.1; a move into a wall stays; ``stay`` stays surely. The state is
s = 4 * p0 + p1, each agent observes its column (0 left, 1 right), the start is s = 6 and the
reward is 1 on entering a state where both agents share a cell. This script writes those
entries (each nonzero T(s' | s, a) once, in state order), with MADP's header, observation and
reward lines verbatim, so the model is MADP's; only the order of the T lines differs.
"""

from fractions import Fraction
from pathlib import Path

from theory.dpomdp_format import format_number

MOVES = {"up": (-1, 0), "down": (1, 0), "left": (0, -1), "right": (0, 1)}
ACTIONS = ("up", "down", "left", "right", "stay")
HEADER = """# Meeting in a 2x2 grid DEC-POMDP description
# GridSmall.dpomdp
# Problem appeared in (Bernstein, Hansen & Zilberstein, IJCAI 2005).
# This is the version with 2 observations per agents (Amato,
# Bernstein & Zilberstein, AAMAS Workshop on Multi-Agent Sequential
# Decision Making in Uncertain Domains (MSDM) 2006).
#
# .dpomdp description converted from .posg description provided at
# http://rbr.cs.umass.edu/~camato/decpomdp/GridSmall.posg
# Fixed rounding errors (e.g., replaced 0.63999 with 0.64).
# (ratebound: T lines regenerated in state order by tests/data/madp/regenerate_gridsmall.py)
agents: 2
discount: 0.9
values: reward
states: 16
start:
0.0 0.0 0.0 0.0 0.0 0.0 1.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0 0.0
actions:
up down left right stay
up down left right stay
observations:
nnnnnynnn nnnynnnnn
nnnnnynnn nnnynnnnn
"""
TAIL_O = ["nnnnnynnn", "nnnynnnnn"]


def step(p: int, d: tuple[int, int]) -> int:
    r, c = divmod(p, 2)
    r2, c2 = r + d[0], c + d[1]
    return 2 * r2 + c2 if 0 <= r2 < 2 and 0 <= c2 < 2 else p


def agent_kernel(p: int, action: str) -> dict[int, Fraction]:
    if action == "stay":
        return {p: Fraction(1)}
    out: dict[int, Fraction] = {}
    for name, d in MOVES.items():
        q = step(p, d)
        out[q] = out.get(q, Fraction(0)) + (Fraction(6, 10) if name == action else Fraction(1, 10))
    out[p] = out.get(p, Fraction(0)) + Fraction(1, 10)
    return out


def text() -> str:
    lines = [HEADER.rstrip("\n")]
    for s in range(16):
        p0, p1 = divmod(s, 4)
        for a0 in ACTIONS:
            for a1 in ACTIONS:
                k0, k1 = agent_kernel(p0, a0), agent_kernel(p1, a1)
                for q0 in sorted(k0):
                    for q1 in sorted(k1):
                        prob = format_number(k0[q0] * k1[q1])
                        lines.append(f"T: {a0} {a1} : {s} : {4 * q0 + q1} : {prob}")
    for s in range(16):
        p0, p1 = divmod(s, 4)
        lines.append(f"O: * : {s} : {TAIL_O[p0 % 2]} {TAIL_O[p1 % 2]} : 1.0")
    for s in (0, 5, 10, 15):
        lines.append(f"R: * : * : {s} : * : 1.0")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    Path(__file__).with_name("GridSmall.dpomdp").write_text(text())
