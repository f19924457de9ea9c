"""The result object every check in ``proofs_checks`` returns."""

from __future__ import annotations

from dataclasses import dataclass, field

__all__ = ["Check"]


@dataclass(frozen=True)
class Check:
    """A checked claim: whether it holds, its numbers, and a witness when it does not.

    Truthy exactly when the claim holds, so ``assert check, check.witness`` reads naturally.
    """

    name: str
    ok: bool
    numbers: dict = field(default_factory=dict)
    witness: object | None = None

    def __bool__(self) -> bool:
        return self.ok
