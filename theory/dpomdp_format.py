r"""Reader and writer for the MADP ``.dpomdp`` text format (two agents).

The dialect read here (the rules of ``design.md``):

* a line whose first non-blank character is ``#`` is a comment;
* the header entries ``agents, discount, values, states, start, actions, observations`` appear
  once each, in that order, before any model entry. ``agents`` must be 2 (a count or two
  names); ``values`` is ``reward`` or ``cost`` (costs are negated); ``states`` is a count or a
  list of names; ``start`` is a probability vector, ``uniform``, one state name, or
  ``start include: names`` / ``start exclude: names`` (uniform over a subset); ``actions`` and
  ``observations`` give one line per agent, a count or a list of names (a count ``n`` names
  them ``0 .. n-1``);
* model entries, in any order, later ones overwriting earlier ones::

      T: ja : s : s' : p        T: ja : s :  <vector over s'>    T: ja :  <S x S matrix>
      O: ja : s' : jo : p       O: ja : s' : <vector over jo>    O: ja :  <S x JO matrix>
      R: ja : s : s' : jo : r   R: ja : s : s' : <vector over jo>  R: ja : s : <S x JO matrix>

  where a joint action ``ja`` (joint observation ``jo``) is either one token -- ``*`` or a
  joint index, the last agent enumerated fastest -- or one token per agent (a name, an index,
  or ``*``); a state is a name, an index or ``*``. Matrices and vectors may instead be the
  keyword ``uniform`` (rows uniform), and a square matrix the keyword ``identity``. The data of
  an entry may follow its last colon on the same line or fill the next lines.

Numbers are read as exact :class:`~fractions.Fraction` (decimal text is exact: ``0.7225`` is
``289/400``); as a small extension the reader also accepts ``p/q``, which the writer uses for a
Fraction whose decimal expansion does not terminate. With ``exact=False`` (the default) the model
is converted to float64 before validation, so float files whose rows sum to one only within
:data:`theory.decpomdp.FLOAT_TOLERANCE` still load. The expected reward
:math:`r(s,a) = \sum_{s',o} T\,O\,R` is taken exactly and rounded once; where ``R`` does not
depend on :math:`(s', o)` it is that constant.

The format carries no horizon and no channel: :func:`read_dpomdp` takes ``horizon``,
``messages`` and ``rates`` as arguments. A malformed file raises :class:`DpomdpSyntaxError`
naming the source, the line and the problem.

>>> text = '''agents: 2
... discount: 1
... values: reward
... states: a b
... start: uniform
... actions:
... x
... y z
... observations:
... o
... p
... T: * :
... identity
... O: * :
... uniform
... R: * 1 : * : * : * : 3
... '''
>>> m = loads_dpomdp(text, horizon=2)
>>> m.reward[:, 0, :].tolist()
[[0.0, 3.0], [0.0, 3.0]]
>>> loads_dpomdp(dumps_dpomdp(m), horizon=2) == m
True
"""

from __future__ import annotations

import gzip
import math
import os
import re
import tempfile
import warnings
import zlib
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from theory.decpomdp import DecPOMDP, expected_reward
from theory.memory_guard import check_memory

__all__ = [
    "DpomdpSyntaxError",
    "DpomdpTruncationWarning",
    "decode_dpomdp",
    "dumps_dpomdp",
    "format_number",
    "loads_dpomdp",
    "read_dpomdp",
    "write_dpomdp",
]

#: Largest full reward table R[s, a0, a1, s', o0, o1] kept on a model (entries); a file whose
#: rewards depend on s' or o keeps only the expected reward beyond it.
FULL_REWARD_LIMIT = 1_000_000

HEADER = ("agents", "discount", "values", "states", "start", "actions", "observations")
_ENTRY = re.compile(
    r"^\s*(agents|discount|values|states|start|actions|observations|T|O|R)"
    r"(?:\s+(include|exclude))?\s*:(.*)$"
)


_CONTROL = re.compile(r"[\x00-\x08\x0b\x0e-\x1f\x7f]")


class DpomdpSyntaxError(ValueError):
    """A malformed ``.dpomdp`` file; the message names the source and the line."""


@dataclass
class _Entry:
    key: str
    qualifier: str | None
    rest: str
    line: int
    data: list[tuple[int, str]]


def _number(token: str, source: str, line: int, exact: bool = True) -> Fraction | float:
    """``token`` as an exact Fraction, or (``exact=False``) as the nearest float."""
    try:
        if exact:
            return Fraction(token)
        try:
            return float(token)
        except ValueError:
            if "/" not in token:
                raise
            return float(Fraction(token))
    except (ValueError, ZeroDivisionError):
        raise DpomdpSyntaxError(f"{source}:{line}: expected a number, got {token!r}") from None


def _entries(text: str, source: str) -> list[_Entry]:
    entries: list[_Entry] = []
    for k, raw in enumerate(text.splitlines(), start=1):
        stripped = raw.strip()
        if not stripped or stripped.startswith("#"):
            continue
        m = _ENTRY.match(raw)
        if m:
            entries.append(_Entry(m.group(1), m.group(2), m.group(3), k, []))
        elif not entries:
            raise DpomdpSyntaxError(
                f"{source}:{k}: {stripped[:40]!r} is not an entry (expected 'agents:' first)"
            )
        else:
            entries[-1].data.append((k, stripped))
    return entries


def _tokens(entry: _Entry, first: str | None = None) -> list[tuple[int, str]]:
    """All whitespace tokens of an entry after its colon, with their line numbers."""
    head = entry.rest if first is None else first
    out = [(entry.line, t) for t in head.split()]
    for line, text in entry.data:
        out.extend((line, t) for t in text.split())
    return out


def _name_list(
    tokens: list[str], what: str, source: str, line: int, *, allow_count: bool = True
) -> tuple[str, ...]:
    if not tokens:
        raise DpomdpSyntaxError(f"{source}:{line}: {what}: no names or count given")
    if allow_count and len(tokens) == 1 and tokens[0].isdigit():
        n = int(tokens[0])
        if n < 1:
            raise DpomdpSyntaxError(f"{source}:{line}: {what}: count {n} must be at least 1")
        return tuple(str(i) for i in range(n))
    if len(set(tokens)) != len(tokens):
        raise DpomdpSyntaxError(f"{source}:{line}: {what}: duplicate names in {tokens}")
    return tuple(tokens)


class _Parser:
    def __init__(
        self, text: str, source: str, exact: bool = True, max_memory: int | None = None
    ) -> None:
        self.source = source
        self.exact = exact
        self.max_memory = max_memory
        # A float entry is 8 bytes; a Fraction entry a pointer and, where not shared, an object.
        self.entry_bytes = 64 if exact else 8
        self.dtype = object if exact else np.float64
        self.entries = _entries(text, source)
        self._lookups: dict[int, tuple[dict[str, int], Sequence[str]]] = {}

    def check_reward(self, line: int, entries: int) -> None:
        """Refuse a reward table of ``entries`` entries over the memory limit."""
        check_memory(
            2 * entries * self.entry_bytes,
            self.max_memory,
            f"{self.source}:{line}: a reward depending on the next state or observation",
        )

    def ratio(self, p: int, q: int) -> Fraction | float:
        """``p/q`` in the parser's arithmetic."""
        return Fraction(p, q) if self.exact else p / q

    def err(self, line: int, msg: str) -> DpomdpSyntaxError:
        return DpomdpSyntaxError(f"{self.source}:{line}: {msg}")

    # -------------------------------------------------------------- selectors
    def _index(self, token: str, names: Sequence[str], what: str, line: int) -> list[int]:
        if token == "*":
            return list(range(len(names)))
        lookup = self._lookups.get(id(names))
        if lookup is None:
            lookup = self._lookups[id(names)] = ({n: k for k, n in enumerate(names)}, names)
        k = lookup[0].get(token)
        if k is not None:
            return [k]
        if token.isdigit() and int(token) < len(names):
            return [int(token)]
        raise self.err(line, f"unknown {what} {token!r} (known: {' '.join(names)})")

    def _joint(
        self, field: str, names: tuple[tuple[str, ...], tuple[str, ...]], what: str, line: int
    ) -> list[tuple[int, int]]:
        toks = field.split()
        n0, n1 = len(names[0]), len(names[1])
        if len(toks) == 1:
            t = toks[0]
            if t == "*":
                return [(i, j) for i in range(n0) for j in range(n1)]
            if t.isdigit():
                k = int(t)
                if k >= n0 * n1:
                    raise self.err(line, f"joint {what} index {k} out of range 0..{n0 * n1 - 1}")
                return [divmod(k, n1)]
            raise self.err(
                line,
                f"joint {what} {t!r}: give one {what} per agent or a joint index "
                f"(last agent fastest)",
            )
        if len(toks) != 2:
            raise self.err(line, f"joint {what} {field.strip()!r}: expected 2 agents' {what}s")
        first = self._index(toks[0], names[0], f"{what} of agent 0", line)
        second = self._index(toks[1], names[1], f"{what} of agent 1", line)
        return [(i, j) for i in first for j in second]

    # -------------------------------------------------------------- data blocks
    def _block(
        self, entry: _Entry, tail: str, shape: tuple[int, ...], keywords: bool
    ) -> np.ndarray:
        """Numbers (or ``uniform``/``identity``) of an entry, as an object array ``shape``."""
        toks = [(entry.line, t) for t in tail.split()]
        for line, text in entry.data:
            toks.extend((line, t) for t in text.split())
        if not toks:
            raise self.err(entry.line, f"{entry.key}: no values given")
        words = [t for _, t in toks]
        if len(words) == 1 and words[0] in ("uniform", "identity"):
            if not keywords:
                raise self.err(toks[0][0], f"{entry.key}: {words[0]!r} is not allowed here")
            out = np.empty(shape, dtype=self.dtype)
            if words[0] == "uniform":
                out[...] = self.ratio(1, shape[-1])
                return out
            if len(shape) != 2 or shape[0] != shape[1]:
                raise self.err(
                    toks[0][0], f"{entry.key}: 'identity' needs a square matrix, not {shape}"
                )
            out[...] = self.ratio(0, 1)
            for i in range(shape[0]):
                out[i, i] = self.ratio(1, 1)
            return out
        size = math.prod(shape)
        if len(words) != size:
            line = toks[min(len(toks), size) - 1][0] if toks else entry.line
            raise self.err(
                line,
                f"{entry.key}: expected {size} numbers (shape {shape}), got {len(words)}",
            )
        out = np.empty(size, dtype=self.dtype)
        if self.exact:
            out[:] = [_number(t, self.source, line) for line, t in toks]
        else:
            try:
                out[:] = [float(t) for t in words]
            except ValueError:
                out[:] = [_number(t, self.source, line, False) for line, t in toks]
        return out.reshape(shape)

    # -------------------------------------------------------------- main
    def parse(self, *, horizon, exact, messages, rates, name) -> DecPOMDP:
        entries = self.entries
        if not entries:
            raise self.err(1, "empty file: no 'agents:' entry")
        header: dict[str, _Entry] = {}
        pos = 0
        for expected in HEADER:
            if pos >= len(entries) or entries[pos].key != expected:
                got = entries[pos] if pos < len(entries) else None
                where = got.line if got else entries[-1].line
                if got is not None and got.key in header:
                    raise self.err(where, f"header entry {got.key!r} appears twice")
                found = got.key if got else "end of file"
                raise self.err(where, f"expected header entry {expected!r} here, found {found!r}")
            if entries[pos].qualifier is not None and expected != "start":
                raise self.err(entries[pos].line, f"{expected!r} takes no include/exclude")
            header[expected] = entries[pos]
            pos += 1
        body = entries[pos:]
        for e in body:
            if e.key in HEADER:
                raise self.err(e.line, f"header entry {e.key!r} after the model entries (or twice)")

        # agents
        e = header["agents"]
        toks = [t for _, t in _tokens(e)]
        if len(toks) == 1 and toks[0].isdigit():
            n_agents = int(toks[0])
        else:
            n_agents = len(toks)
        if n_agents != 2:
            raise self.err(e.line, f"agents: {n_agents} agents; only two-agent files are read")
        # discount
        e = header["discount"]
        toks = _tokens(e)
        if len(toks) != 1:
            raise self.err(e.line, "discount: expected one number")
        discount = _number(toks[0][1], self.source, toks[0][0])
        # values
        e = header["values"]
        toks = [t for _, t in _tokens(e)]
        if toks not in (["reward"], ["cost"]):
            raise self.err(e.line, f"values: expected 'reward' or 'cost', got {' '.join(toks)!r}")
        sign = 1 if toks == ["reward"] else -1
        # states
        e = header["states"]
        states = _name_list([t for _, t in _tokens(e)], "states", self.source, e.line)
        S = len(states)
        # start
        e = header["start"]
        toks = _tokens(e)
        words = [t for _, t in toks]
        initial = np.empty(S, dtype=object)
        if e.qualifier is not None:
            chosen = set()
            for line, t in toks:
                chosen.update(self._index(t, states, "state", line))
            if e.qualifier == "exclude":
                chosen = set(range(S)) - chosen
            if not chosen:
                raise self.err(e.line, f"start {e.qualifier}: leaves no state")
            for s in range(S):
                initial[s] = Fraction(1, len(chosen)) if s in chosen else Fraction(0)
        elif words == ["uniform"]:
            initial[:] = Fraction(1, S)
        elif len(words) == 1 and words[0] in states:
            initial[:] = Fraction(0)
            initial[states.index(words[0])] = Fraction(1)
        elif len(words) == S:
            initial[:] = [_number(t, self.source, line) for line, t in toks]
        else:
            raise self.err(
                e.line,
                f"start: expected {S} probabilities, 'uniform' or a state name, got {words}",
            )
        # actions, observations: one line per agent
        per_agent = {}
        for key in ("actions", "observations"):
            e = header[key]
            lines = ([(e.line, e.rest.strip())] if e.rest.strip() else []) + e.data
            if len(lines) != 2:
                raise self.err(
                    e.line, f"{key}: expected one line per agent (2 lines), got {len(lines)}"
                )
            per_agent[key] = tuple(
                _name_list(text.split(), f"{key} of agent {i}", self.source, line)
                for i, (line, text) in enumerate(lines)
            )
        actions = per_agent["actions"]
        observations = per_agent["observations"]
        A0, A1 = len(actions[0]), len(actions[1])
        O0, O1 = len(observations[0]), len(observations[1])

        # Tables built here, then copied by the model and by the solver's float view.
        entries = S * A0 * A1 * S + A0 * A1 * S * O0 * O1 + S * A0 * A1
        check_memory(
            3 * entries * self.entry_bytes,
            self.max_memory,
            f"{self.source}: the model's tables ({S} states, actions {A0}x{A1}, "
            f"observations {O0}x{O1})",
        )
        zero = self.ratio(0, 1)
        T = np.full((S, A0, A1, S), zero, dtype=self.dtype)
        O = np.full((A0, A1, S, O0, O1), zero, dtype=self.dtype)
        # R is kept with singleton axes for s' and the joint observation until an entry
        # depends on them (most files give R(s, a) only): a full (S, A, A, S, O, O) table is
        # built only when the file needs it.
        R = np.full((S, A0, A1, 1, 1, 1), zero, dtype=self.dtype)
        by_next = by_obs = False  # whether R has been widened to s' / to joint observations

        def every(n: int, sel: list[int] | None) -> list[int] | slice:
            return slice(None) if sel is None or len(sel) == n else sel

        for e in body:
            fields = e.rest.split(":")
            sels, tail = [f.strip() for f in fields[:-1]], fields[-1]
            if not sels:
                raise self.err(e.line, f"{e.key}: missing the joint action before ':'")
            jas = self._joint(sels[0], actions, "action", e.line)
            if e.key == "T":
                if len(sels) > 3:
                    raise self.err(e.line, "T: too many fields (T: ja : s : s' : p)")
                ss = self._index(sels[1], states, "state", e.line) if len(sels) > 1 else None
                tt = self._index(sels[2], states, "state", e.line) if len(sels) > 2 else None
                if ss is None:
                    block = self._block(e, tail, (S, S), True)
                elif tt is None:
                    block = self._block(e, tail, (S,), True)
                else:
                    block = self._block(e, tail, (1,), False)[0]
                if ss is not None and tt is not None and len(ss) == len(tt) == len(jas) == 1:
                    T[ss[0], jas[0][0], jas[0][1], tt[0]] = block  # the common one-entry line
                    continue
                for a0, a1 in jas:
                    if ss is None:
                        T[:, a0, a1, :] = block
                    elif tt is None:
                        T[np.ix_(ss, [a0], [a1])] = block
                    else:
                        T[np.ix_(ss, [a0], [a1], tt)] = block
            elif e.key == "O":
                if len(sels) > 3:
                    raise self.err(e.line, "O: too many fields (O: ja : s' : jo : p)")
                tt = self._index(sels[1], states, "state", e.line) if len(sels) > 1 else None
                jos = (
                    self._joint(sels[2], observations, "observation", e.line)
                    if len(sels) > 2
                    else None
                )
                if tt is None:
                    block = self._block(e, tail, (S, O0 * O1), True).reshape(S, O0, O1)
                    for a0, a1 in jas:
                        O[a0, a1] = block
                elif jos is None:
                    block = self._block(e, tail, (O0 * O1,), True).reshape(O0, O1)
                    for a0, a1 in jas:
                        O[a0, a1, tt] = block
                else:
                    p = self._block(e, tail, (1,), False)[0]
                    if len(jas) == len(tt) == len(jos) == 1:
                        O[jas[0][0], jas[0][1], tt[0], jos[0][0], jos[0][1]] = p
                        continue
                    x, y = np.array(jos).T
                    for a0, a1 in jas:
                        for t in tt:
                            O[a0, a1, t, x, y] = p
            else:  # R
                if len(sels) < 2:
                    raise self.err(e.line, "R: needs at least 'R: ja : s :' before the values")
                if len(sels) > 4:
                    raise self.err(e.line, "R: too many fields (R: ja : s : s' : jo : r)")
                ss = self._index(sels[1], states, "state", e.line)
                tt = self._index(sels[2], states, "state", e.line) if len(sels) > 2 else None
                jos = (
                    self._joint(sels[3], observations, "observation", e.line)
                    if len(sels) > 3
                    else None
                )
                if tt is None:
                    block = self._block(e, tail, (S, O0 * O1), False).reshape(S, O0, O1)
                elif jos is None:
                    block = self._block(e, tail, (O0 * O1,), False).reshape(O0, O1)
                else:
                    block = self._block(e, tail, (1,), False)[0]
                # Widen R where this entry distinguishes next states or observations.
                if (tt is None or len(tt) < S) and not by_next:
                    self.check_reward(e.line, R.size * S)
                    R, by_next = np.repeat(R, S, axis=3), True
                if (tt is None or jos is None or len(jos) < O0 * O1) and not by_obs:
                    self.check_reward(e.line, R.size * O0 * O1)
                    R, by_obs = np.repeat(np.repeat(R, O0, axis=4), O1, axis=5), True
                nxt = tt if by_next else [0]
                if not by_obs and len(ss) == len(nxt) == len(jas) == 1 and tt is not None:
                    R[ss[0], jas[0][0], jas[0][1], nxt[0]] = block  # the common R(s, a) line
                    continue
                for a0, a1 in jas:
                    if tt is None:
                        R[np.ix_(ss, [a0], [a1])] = block
                    elif jos is None:
                        R[np.ix_(ss, [a0], [a1], nxt)] = block
                    elif not by_obs:
                        R[np.ix_(ss, [a0], [a1], nxt)] = block
                    else:
                        for x, y in jos:
                            R[np.ix_(ss, [a0], [a1], nxt, [x], [y])] = block
        return self._model(
            R if sign > 0 else -R,
            by_next or by_obs,
            states=states,
            actions=actions,
            observations=observations,
            initial=initial,
            transition=T,
            observation=O,
            horizon=horizon,
            discount=discount,
            messages=messages,
            rates=rates,
            name=name,
        )

    def _model(self, R: np.ndarray, full_form: bool, **kwargs) -> DecPOMDP:
        """The model, its expected reward taken from ``R`` (singleton axes: not depending on
        the next state or the joint observation). The expectation is exact for Fractions; a
        full reward form is kept when the file has one and it is small."""
        T, O = kwargs["transition"], kwargs["observation"]
        S, A0, A1 = T.shape[:3]
        O0, O1 = O.shape[3:]
        if not self.exact:
            for key in ("initial", "transition", "observation"):
                kwargs[key] = np.array(kwargs[key], dtype=np.float64)
            kwargs["discount"] = float(kwargs["discount"])
            T, O = kwargs["transition"], kwargs["observation"]
        if not full_form:
            return DecPOMDP(reward=R[:, :, :, 0, 0, 0], **kwargs)
        if R.shape[4:] == (1, 1):
            # R(s, a, s'): its expectation needs only T (each O row sums to one).
            Rs = R[:, :, :, :, 0, 0]
            if self.exact:
                reward = np.empty((S, A0, A1), dtype=object)
                for idx in np.ndindex(S, A0, A1):
                    reward[idx] = sum((T[idx] * Rs[idx]).tolist(), Fraction(0))
            else:
                reward = np.einsum("sabt,sabt->sab", T, Rs)
        else:
            reward = expected_reward(T, O, np.broadcast_to(R, (S, A0, A1, S, O0, O1)))
        full = None
        if S * A0 * A1 * S * O0 * O1 <= FULL_REWARD_LIMIT:
            full = np.broadcast_to(R, (S, A0, A1, S, O0, O1))
        return DecPOMDP(reward=reward, reward_full=full, **kwargs)


def loads_dpomdp(
    text: str,
    *,
    horizon: int = 1,
    exact: bool = False,
    messages: tuple[int, int] = (1, 1),
    rates: tuple[float, float] = (0.0, 0.0),
    name: str = "dpomdp",
    source: str = "<string>",
    max_memory: int | None = None,
) -> DecPOMDP:
    """Parse ``.dpomdp`` text into a :class:`~theory.decpomdp.DecPOMDP`.

    Parameters
    ----------
    text
        The file's contents.
    horizon, messages, rates
        What the format does not carry.
    exact
        Keep every number as a Fraction (rows must then sum to one exactly).
    name, source
        The model's name, and the source named in syntax errors.
    max_memory
        Refuse (:class:`~theory.memory_guard.MemoryLimitError`) a file whose tables are
        estimated, from the sizes in its header, to need more bytes; ``None``: no limit.

    Raises
    ------
    DpomdpSyntaxError
        A malformed line (named by ``source:line``).
    theory.decpomdp.DecPOMDPError
        A well-formed file describing an invalid model (e.g. a row not summing to one).
    """
    return _Parser(text, source, exact, max_memory).parse(
        horizon=horizon, exact=exact, messages=messages, rates=rates, name=name
    )


class DpomdpTruncationWarning(UserWarning):
    """A file that looks cut short: entries it omits would silently default to zero."""


def decode_dpomdp(data: bytes, source: str) -> str:
    r"""The text of a ``.dpomdp`` file's bytes (gzip-compressed or not), or a
    :class:`DpomdpSyntaxError` naming the byte offset and line of the first bad byte.

    Bad bytes are those that are not UTF-8 and control characters other than tab, newline,
    carriage return and form feed (a NUL is the usual sign of a binary or corrupted file). A
    file whose last line has no newline gets a :class:`DpomdpTruncationWarning`: a cut list of
    sparse entries (``R: ... : r`` lines) parses, and the entries it lost would read as zero.

    >>> decode_dpomdp(b"agents: 2\n", "f")
    'agents: 2\n'
    >>> decode_dpomdp(b"agents: 2\n\xff\n", "f")
    Traceback (most recent call last):
    ...
    theory.dpomdp_format.DpomdpSyntaxError: f: byte 10 (line 2): 0xff is not UTF-8 text
    """
    if data[:2] == b"\x1f\x8b":
        try:
            data = gzip.decompress(data)
        except (OSError, EOFError, zlib.error) as exc:
            raise DpomdpSyntaxError(f"{source}: corrupt gzip data ({exc})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data.count(b"\n", 0, exc.start) + 1
        raise DpomdpSyntaxError(
            f"{source}: byte {exc.start} (line {line}): 0x{data[exc.start]:02x} is not UTF-8 text"
        ) from None
    bad = _CONTROL.search(text)
    if bad is not None:
        offset = len(text[: bad.start()].encode("utf-8"))
        line = text.count("\n", 0, bad.start()) + 1
        raise DpomdpSyntaxError(
            f"{source}: byte {offset} (line {line}): control character "
            f"0x{ord(bad.group()):02x} in a text file"
        )
    if text and not text.endswith("\n"):
        line = text.count("\n") + 1
        warnings.warn(
            f"{source}:{line}: the file ends without a newline, as a cut file does; entries "
            "missing from a truncated list would read as zero",
            DpomdpTruncationWarning,
            stacklevel=3,
        )
    return text


def read_dpomdp(path: str | os.PathLike, **kwargs) -> DecPOMDP:
    """Read a ``.dpomdp`` file (or a gzip-compressed one, ``.dpomdp.gz``); the model is named
    after the file's stem unless ``name``. Bad bytes raise :class:`DpomdpSyntaxError` naming
    the byte offset (:func:`decode_dpomdp`)."""
    path = Path(path)
    stem = path.name.split(".")[0] if path.name.endswith(".gz") else path.stem
    kwargs.setdefault("name", stem)
    return loads_dpomdp(decode_dpomdp(path.read_bytes(), str(path)), source=str(path), **kwargs)


def format_number(x) -> str:
    """Shortest exact text for a number: ``repr`` of a float, a decimal or ``p/q`` Fraction.

    >>> format_number(Fraction(289, 400)), format_number(Fraction(1, 3)), format_number(0.1)
    ('0.7225', '1/3', '0.1')
    >>> format_number(Fraction(-3)), format_number(2.0)
    ('-3', '2')
    """
    if isinstance(x, Fraction):
        num, den = x.numerator, x.denominator
        d, twos, fives = den, 0, 0
        while d % 2 == 0:
            d //= 2
            twos += 1
        while d % 5 == 0:
            d //= 5
            fives += 1
        if d != 1:
            return f"{num}/{den}"
        k = max(twos, fives)
        if k == 0:
            return str(num)
        scaled = num * 10**k // den
        sign = "-" if scaled < 0 else ""
        digits = str(abs(scaled)).rjust(k + 1, "0")
        text = f"{sign}{digits[:-k]}.{digits[-k:]}".rstrip("0").rstrip(".")
        return text
    x = float(x)
    if x.is_integer() and abs(x) < 1e16:
        return str(int(x))
    return repr(x)


def _check_name(n: str, what: str) -> None:
    if not n or any(c.isspace() for c in n) or ":" in n or n.startswith("#") or n == "*":
        raise ValueError(f"cannot write {what} name {n!r} to .dpomdp (blank, ':', '#', or '*')")
    if n in ("uniform", "identity"):
        raise ValueError(f"cannot write {what} name {n!r} to .dpomdp (a keyword)")


def dumps_dpomdp(model: DecPOMDP) -> str:
    """The ``.dpomdp`` text of ``model`` (exact: reading it back gives an equal model).

    The full reward form is written when the model has one, else ``R: ja : s : * : * : r``.
    Horizon and channel are not part of the format (they are noted in a comment only).
    """
    for s in model.states:
        _check_name(s, "state")
    for i in range(2):
        for a in model.actions[i]:
            _check_name(a, f"agent {i} action")
        for o in model.observations[i]:
            _check_name(o, f"agent {i} observation")
    f = format_number
    out = [
        f"# {model.name}: written by ratebound (horizon {model.horizon}, "
        f"messages {model.messages}, rates {model.rates} are not part of the format)",
        "agents: 2",
        f"discount: {f(model.discount)}",
        "values: reward",
        "states: " + " ".join(model.states),
        "start:",
        " ".join(f(p) for p in model.initial),
        "actions:",
        " ".join(model.actions[0]),
        " ".join(model.actions[1]),
        "observations:",
        " ".join(model.observations[0]),
        " ".join(model.observations[1]),
    ]
    S = model.n_states
    A0, A1 = model.n_actions
    for a0 in range(A0):
        for a1 in range(A1):
            ja = f"{model.actions[0][a0]} {model.actions[1][a1]}"
            for s in range(S):
                out.append(f"T: {ja} : {model.states[s]} :")
                out.append(" ".join(f(p) for p in model.transition[s, a0, a1]))
            for t in range(S):
                out.append(f"O: {ja} : {model.states[t]} :")
                out.append(" ".join(f(p) for p in model.observation[a0, a1, t].reshape(-1)))
            for s in range(S):
                if model.reward_full is not None:
                    for t in range(S):
                        out.append(f"R: {ja} : {model.states[s]} : {model.states[t]} :")
                        row = model.reward_full[s, a0, a1, t].reshape(-1)
                        out.append(" ".join(f(r) for r in row))
                else:
                    out.append(
                        f"R: {ja} : {model.states[s]} : * : * : {f(model.reward[s, a0, a1])}"
                    )
    return "\n".join(out) + "\n"


def write_dpomdp(model: DecPOMDP, path: str | os.PathLike, *, overwrite: bool = False) -> Path:
    """Write ``model`` to ``path`` atomically; refuse to replace a different existing file.

    An existing file with identical contents is left as it is; a different one raises
    :class:`FileExistsError` unless ``overwrite``.
    """
    path = Path(path)
    text = dumps_dpomdp(model)
    if path.exists() and not overwrite:
        if path.read_text() == text:
            return path
        raise FileExistsError(f"{path} exists with different contents; pass overwrite=True")
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path
