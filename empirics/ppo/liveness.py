"""Which inputs of a function its outputs depend on, read off its jaxpr (backward liveness).

A variable of a jaxpr is *live* when some output depends on it. Walking the equations from
the last to the first, an equation with a live output (or with an effect) makes its inputs
live; the function reads an input iff the input's variable is live. Equations that hold
inner jaxprs are handled by rule:

* ``jit``: the inner jaxpr's own liveness, its inputs and outputs matched one to one;
* ``scan`` of ``length >= 1`` over ``(consts, carry, xs) -> (carry', ys)``: with ``N`` the
  carry outputs needed by some iteration, the least fixed point of
  ``N = L ∪ carry_reads(N ∪ Y)`` (``L`` the live final carries, ``Y`` the live ``ys``,
  ``carry_reads(S)`` the carry inputs the body reads for outputs ``S``) over-approximates
  what every iteration must produce, so the initial carry is read iff the body reads it for
  ``N ∪ Y``. A carry the body overwrites before reading is thus not read, one it passes
  through is; ``length == 0`` hands the initial carry straight out. The counts are the
  equation's parameters, or where a JAX does not name them, derived from its avals
  (:func:`scan_layout`);
* every other primitive (``while``, ``cond``, custom derivatives, ...): all inputs live once
  any output is.

The analysis is sound, not exact: an input reported unread influences no output for any
value of any input; the conservative rules may report an input read that is not.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import jax
from jax.extend.core import Jaxpr, JaxprEqn, Literal


def live_inputs(jaxpr: Jaxpr, live_out: Sequence[bool]) -> list[bool]:
    """Per input variable of ``jaxpr``: whether an output marked in ``live_out`` (or an
    effect) depends on it."""
    live = {
        v
        for v, used in zip(jaxpr.outvars, live_out, strict=True)
        if used and not isinstance(v, Literal)
    }
    for eqn in reversed(jaxpr.eqns):
        out = [v in live for v in eqn.outvars]
        if not (any(out) or eqn.effects):
            continue
        for v, used in zip(eqn.invars, _eqn_live_inputs(eqn, out), strict=True):
            if used and not isinstance(v, Literal):
                live.add(v)
    return [v in live for v in jaxpr.invars]


def _eqn_live_inputs(eqn: JaxprEqn, out: list[bool]) -> list[bool]:
    """The inputs of one equation that its live outputs ``out`` depend on."""
    if eqn.effects:
        return [True] * len(eqn.invars)
    name = eqn.primitive.name
    if name in ("jit", "pjit"):
        return live_inputs(eqn.params["jaxpr"].jaxpr, out)
    if name == "scan":
        return _scan_live_inputs(eqn, out)
    return [True] * len(eqn.invars)


def scan_layout(eqn: JaxprEqn, *, from_params: bool = True) -> tuple[int, int, int, Jaxpr]:
    """``(n_consts, n_carry, length, body)`` of a scan equation over ``(consts, carry, xs)
    -> (carry', ys)``.

    Read from the equation's parameters where this JAX names them (``from_params``);
    otherwise derived from the abstract values, which fix both counts. A const or a carry
    enters the body with the aval it has outside, an ``xs`` one loses its leading axis of
    ``length``; a carry leaves the body with its own aval, a ``ys`` gains that axis. So
    ``n_consts + n_carry`` is the number of leading inputs whose aval the body keeps, and
    ``n_carry`` the number of leading outputs whose aval it keeps; the derivation is checked
    against the rest (every later input and output stacked over one ``length``, every carry's
    aval the same in and out) and refused, naming the parameters, where it does not hold.
    """
    p = eqn.params
    body = p.get("jaxpr")
    body = getattr(body, "jaxpr", body)

    def refuse(why: str) -> ValueError:
        return ValueError(
            f"a scan equation {why} (jax {jax.__version__}); its parameters: {', '.join(sorted(p))}"
        )

    if not isinstance(body, Jaxpr):
        raise refuse("without a body jaxpr")
    if from_params and all(k in p for k in ("num_consts", "num_carry", "length")):
        return int(p["num_consts"]), int(p["num_carry"]), int(p["length"]), body
    ins, outs = list(eqn.invars), list(eqn.outvars)
    if len(body.invars) != len(ins) or len(body.outvars) != len(outs):
        raise refuse("whose body's inputs or outputs do not match its own")

    def kept(a, b) -> bool:
        return a.aval.shape == b.aval.shape and a.aval.dtype == b.aval.dtype

    lead = next((i for i, (a, b) in enumerate(zip(ins, body.invars)) if not kept(a, b)), len(ins))
    n_carry = next(
        (j for j, (a, b) in enumerate(zip(outs, body.outvars)) if not kept(a, b)), len(outs)
    )
    n_consts = lead - n_carry
    stacked = list(zip(ins[lead:], body.invars[lead:])) + list(
        zip(outs[n_carry:], body.outvars[n_carry:])
    )
    lengths = {a.aval.shape[0] for a, _ in stacked if a.aval.shape}
    length = p.get("length", next(iter(lengths)) if len(lengths) == 1 else None)
    if length is None:
        raise refuse("whose length cannot be read")
    ok = n_consts >= 0 and all(
        a.aval.shape == (length, *b.aval.shape) and a.aval.dtype == b.aval.dtype for a, b in stacked
    )
    carries = body.invars[n_consts:lead], body.outvars[:n_carry]
    if not ok or not all(kept(a, b) for a, b in zip(*carries, strict=True)):
        raise refuse("whose consts, carry and xs cannot be told apart by their avals")
    return n_consts, n_carry, int(length), body


def _scan_live_inputs(eqn: JaxprEqn, out: list[bool]) -> list[bool]:
    """A scan's live inputs ``(consts, initial carry, xs)``: the fixed point of the module
    docstring, over the layout :func:`scan_layout` reads."""
    n_consts, n_carry, length, body = scan_layout(eqn)
    carry_out, ys = out[:n_carry], out[n_carry:]
    n_xs = len(eqn.invars) - n_consts - n_carry
    if length == 0:
        return [False] * n_consts + list(carry_out) + [False] * n_xs
    need = list(carry_out)
    while True:
        used = live_inputs(body, need + ys)
        carry_in = used[n_consts : n_consts + n_carry]
        grown = [a or b for a, b in zip(need, carry_in, strict=True)]
        if grown == need:
            return used
        need = grown


def read_leaves(fn: Callable[..., Any], *args: Any) -> tuple[Any, ...]:
    """For each argument of ``fn``, a tree of its structure holding, per leaf, whether some
    output of ``fn(*args)`` depends on that leaf's value.

    ``args`` may be arrays or ``jax.ShapeDtypeStruct`` (only shapes and dtypes are used;
    nothing is computed). Sound in the sense of the module docstring: a leaf marked False
    can hold anything without changing any output.
    """
    closed = jax.make_jaxpr(fn)(*args)
    flags = live_inputs(closed.jaxpr, [True] * len(closed.jaxpr.outvars))
    out, start = [], 0
    for arg in args:
        leaves, treedef = jax.tree_util.tree_flatten(arg)
        out.append(jax.tree_util.tree_unflatten(treedef, flags[start : start + len(leaves)]))
        start += len(leaves)
    return tuple(out)
