"""The paper's partially coupled arena: the bimanual arena with non-backdrivable arms.

Everything is :mod:`empirics.arenas.bimanual` -- the XML, the bar held by friction alone, the
widths, horizon, tolerances, rewards and blind mask -- except ``backdrive = 0``: each arm's
joints follow its own servo commands, and the bar's contact forces reach the arm's base
instead of its joints. The blind receiver's proprioception is then a function of its own
actions alone, so the contact does not disclose the target, as the paper specifies.

The value was chosen from the arena's measured properties before any learning run on it
(``results/disclosure.json``, ``results/bimanual_pc_properties.json``): the disclosure
meter's 95% upper bound, the informed scripted team's success over 512 episodes, and an
unchanged ``ratebound arena spec``. ``bimanual`` keeps the backdrivable construction
(``backdrive = 1``) its earlier records were trained on.
"""

from __future__ import annotations

import dataclasses

from empirics.arenas.bimanual import XML_PATH, Bimanual, BimanualConfig

__all__ = ["XML_PATH", "BimanualPC", "default_config"]


def default_config() -> BimanualConfig:
    return dataclasses.replace(BimanualConfig(), backdrive=0.0)


class BimanualPC(Bimanual):
    """The bimanual arena with position-controlled, non-backdrivable arms (``backdrive = 0``)."""

    registry_name = "bimanual_pc"

    def __init__(self, config: BimanualConfig | None = None):
        super().__init__(config or default_config())
