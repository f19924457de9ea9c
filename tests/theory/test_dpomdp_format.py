"""Tests of theory.dpomdp_format: the shared files, round trips, keywords and line errors."""

from __future__ import annotations

import gzip
import warnings
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings

from theory.decpomdp import DecPOMDP, DecPOMDPError
from theory.dpomdp_format import (
    DpomdpSyntaxError,
    DpomdpTruncationWarning,
    decode_dpomdp,
    dumps_dpomdp,
    format_number,
    loads_dpomdp,
    read_dpomdp,
    write_dpomdp,
)
from theory.memory_guard import MemoryLimitError
from theory.strategies import decpomdp_kwargs

HEAD = """agents: 2
discount: 0.95
values: reward
states: s0 s1
start:
0.25 0.75
actions:
a b
c
observations:
yes no
2
"""
BODY = """T: * :
identity
O: * :
uniform
R: * : * : * : * : 1
"""


def test_shared_files_load(shared_dpomdp_dir):
    """Both reference files parse into valid models with their names and sizes."""
    tiger = read_dpomdp(shared_dpomdp_dir / "dectiger.dpomdp", horizon=3)
    assert tiger.states == ("tiger-left", "tiger-right")
    assert tiger.actions[0] == ("listen", "open-left", "open-right")
    assert tiger.observation[0, 0, 0, 0, 0] == pytest.approx(0.7225)
    bc = read_dpomdp(shared_dpomdp_dir / "broadcastChannel.dpomdp", horizon=3, exact=True)
    assert bc.n_states == 4 and bc.initial.tolist() == [0, 0, 0, 1]
    assert bc.transition[0, 0, 0, 2] == Fraction(81, 100)


@settings(max_examples=40)
@given(decpomdp_kwargs(max_states=3, max_actions=3, max_observations=2))
def test_round_trip_float(kwargs):
    """Writing a float model and reading it back gives an equal model (exactly)."""
    m = DecPOMDP(**kwargs)
    back = loads_dpomdp(dumps_dpomdp(m), horizon=m.horizon, name=m.name)
    assert back == m


@settings(max_examples=25)
@given(decpomdp_kwargs(exact=True))
def test_round_trip_exact_with_full_reward(kwargs):
    """An exact model with a full reward R[s,a,s',o] round-trips exactly, the full form too
    (Fractions like 1/3 are written as p/q)."""
    m = DecPOMDP(**kwargs)
    S, (A0, A1), (O0, O1) = m.n_states, m.n_actions, m.n_observations
    full = np.empty((S, A0, A1, S, O0, O1), dtype=object)
    for idx in np.ndindex(full.shape):
        full[idx] = Fraction(sum(idx) % 3 - 1, 3)
    kw = dict(kwargs)
    del kw["reward"]
    m = DecPOMDP.from_full_reward(reward_full=full, **kw)
    back = loads_dpomdp(dumps_dpomdp(m), horizon=m.horizon, exact=True, name=m.name)
    assert back.equals(m, compare_full=True)
    assert back.discount == m.discount


def test_keywords_wildcards_and_overwriting():
    """identity/uniform keywords, joint indices (last agent fastest), later entries overwrite,
    start vectors, a count of observations naming them 0..n-1, and 'cost' negates rewards."""
    text = HEAD + BODY + "R: 1 : s1 : * : * : 5\nR: a c : s1 : * : 1 1 : 7\n"
    m = loads_dpomdp(text, exact=True)
    assert m.observations[1] == ("0", "1")
    assert m.initial.tolist() == [Fraction(1, 4), Fraction(3, 4)]
    assert m.transition[1, 1, 0].tolist() == [0, 1]
    assert m.observation[0, 0, 0, 1, 1] == Fraction(1, 4)
    # joint index 1 = (b, c); (a, c) at s1 earns 1 except 7 on joint observation (no, 1)
    assert m.reward[1, 1, 0] == 5
    assert m.reward[1, 0, 0] == Fraction(3, 4) * 1 + Fraction(1, 4) * 7
    cost = loads_dpomdp(text.replace("values: reward", "values: cost"), exact=True)
    assert cost.reward[1, 1, 0] == -5
    inc = loads_dpomdp(text.replace("start:\n0.25 0.75", "start include: s1"))
    assert inc.initial.tolist() == [0.0, 1.0]
    exc = loads_dpomdp(text.replace("start:\n0.25 0.75", "start exclude: s1"))
    assert exc.initial.tolist() == [1.0, 0.0]
    assert m.discount == Fraction(95, 100)


@pytest.mark.parametrize(
    "text, line, words",
    [
        (HEAD + BODY + "T: a d : * :\nidentity\n", 18, "unknown action of agent 1 'd'"),
        (HEAD + BODY + "O: a c : s0 :\n0.5 0.5\n", 19, "expected 4 numbers"),
        (HEAD + BODY + "R: * : s2 : * : * : 1\n", 18, "unknown state 's2'"),
        (HEAD + BODY + "T: a c : s0 : s1 : abc\n", 18, "expected a number, got 'abc'"),
        (HEAD + BODY + "T: 7 : * :\nuniform\n", 18, "joint action index 7 out of range"),
        (HEAD + BODY + "R: * :\n1 2\n", 18, "R: needs at least"),
        (HEAD.replace("agents: 2", "agents: 3"), 1, "only two-agent files"),
        (HEAD.replace("values: reward", "values: money"), 3, "expected 'reward' or 'cost'"),
        ("discount: 1\n" + HEAD, 1, "expected header entry 'agents' here"),
        (HEAD + "states: s0\n" + BODY, 13, "header entry 'states' after the model entries"),
        ("hello\n" + HEAD, 1, "is not an entry"),
        (HEAD.replace("c\nobs", "obs"), 7, "expected one line per agent"),
    ],
)
def test_malformed_lines_name_the_line(text, line, words):
    """Each malformed file raises DpomdpSyntaxError naming the source, the line and the
    problem."""
    with pytest.raises(DpomdpSyntaxError) as info:
        loads_dpomdp(text, source="f.dpomdp")
    msg = str(info.value)
    assert msg.startswith(f"f.dpomdp:{line}:"), msg
    assert words in msg, msg


def test_unknown_agent_action_message():
    """An unknown per-agent action names the agent and lists the known names."""
    with pytest.raises(DpomdpSyntaxError, match=r"unknown action of agent 1 'd' \(known: c\)"):
        loads_dpomdp(HEAD + BODY + "T: a d : * :\nidentity\n")


def test_invalid_model_in_well_formed_file():
    """A well-formed file whose rows do not sum to one raises the model's validation error."""
    with pytest.raises(DecPOMDPError, match="transition row T"):
        loads_dpomdp(HEAD + BODY + "T: a c : s0 : s1 : 0.5\n")


def test_format_number_is_exact():
    """Numbers are written so that reading them back is exact."""
    for x in [Fraction(1, 3), Fraction(-7, 40), Fraction(5), 0.1, -2.5e-17, 1e300]:
        assert type(x)(Fraction(format_number(x))) == x


def test_write_refuses_to_clobber(tmp_path):
    """write_dpomdp writes atomically, accepts identical contents, refuses different ones."""
    a = loads_dpomdp(HEAD + BODY)
    b = a.replace(discount=0.5)
    path = write_dpomdp(a, tmp_path / "m.dpomdp")
    assert read_dpomdp(path) == a.replace(name="m")
    write_dpomdp(a, path)
    with pytest.raises(FileExistsError):
        write_dpomdp(b, path)
    write_dpomdp(b, path, overwrite=True)
    assert read_dpomdp(path).discount == 0.5
    assert [p.name for p in tmp_path.iterdir()] == ["m.dpomdp"]


def test_docstring_examples():
    """The module's docstring examples hold."""
    import doctest

    import theory.dpomdp_format as module

    assert doctest.testmod(module, optionflags=doctest.ELLIPSIS).failed == 0


# ------------------------------------------------------------------ fast reading and guards
MADP = Path(__file__).resolve().parents[1] / "data" / "madp"
SMALL_MADP = [
    "dectiger",
    "dectiger_skewed",
    "broadcastChannel",
    "recycling",
    "2generals",
    "prisoners",
    "relay4",
]


@pytest.mark.parametrize("name", SMALL_MADP)
def test_float_reader_agrees_with_exact_reader(name):
    """The float reader gives, entry by entry, the nearest floats to the exact reader's
    Fractions (within one rounding of the expected reward), on every small MADP file."""
    path = MADP / f"{name}.dpomdp"
    fast = read_dpomdp(path, horizon=2)
    exact = read_dpomdp(path, horizon=2, exact=True)
    assert fast.transition.dtype == np.float64
    for key in ("initial", "transition", "observation"):
        assert np.array_equal(getattr(fast, key), getattr(exact, key).astype(float)), key
    assert np.allclose(fast.reward, exact.reward.astype(float), rtol=0, atol=1e-12)
    assert fast.discount == float(exact.discount)


def test_reward_on_next_state_is_marginalised():
    """R given per next state (``R: ja : s : s' : * : r``, as in fire fighting) is averaged
    over T; R per joint observation over T and O; the full form is kept for a small model."""
    text = HEAD + "T: * :\nuniform\nO: * :\nuniform\nR: * : * : s1 : * : 4\n"
    text += "R: a c : s0 : s0 : yes 0 : 8\n"
    for exact in (True, False):
        m = loads_dpomdp(text, exact=exact)
        assert m.reward[1, 1, 0] == 2  # half the mass moves to s1
        assert m.reward[0, 0, 0] == 2 + Fraction(1, 2) * Fraction(1, 4) * 8
        assert m.reward_full is not None and m.reward_full[0, 0, 0, 0, 0, 0] == 8


def test_gzip_and_stem(tmp_path):
    """A gzip-compressed file reads to the same model, named after the stem before .dpomdp."""
    raw = (MADP / "dectiger.dpomdp").read_bytes()
    gz = tmp_path / "tiger.dpomdp.gz"
    gz.write_bytes(gzip.compress(raw))
    plain = tmp_path / "tiger.dpomdp"
    plain.write_bytes(raw)
    assert read_dpomdp(gz, horizon=2) == read_dpomdp(plain, horizon=2)
    assert read_dpomdp(gz).name == "tiger"


def test_bad_bytes_name_offset_and_line():
    """Bytes that are not UTF-8, control characters and corrupt gzip data raise
    DpomdpSyntaxError naming the source, the byte offset and the line."""
    with pytest.raises(DpomdpSyntaxError, match=r"^f: byte 12 \(line 2\): 0xff is not UTF-8"):
        decode_dpomdp(b"agents: 2\n# \xff\n", "f")
    with pytest.raises(DpomdpSyntaxError, match=r"^f: byte 3 \(line 1\): control character 0x07"):
        decode_dpomdp(b"age\x07nts\n", "f")
    with pytest.raises(DpomdpSyntaxError, match=r"^f: corrupt gzip data"):
        decode_dpomdp(b"\x1f\x8bnot gzip", "f")


def test_missing_final_newline_warns():
    """Text that ends without a newline (a cut file) warns, naming its last line; a complete
    file does not."""
    with pytest.warns(DpomdpTruncationWarning, match=r"^f:3: the file ends without a newline"):
        decode_dpomdp(b"a\nb\nR: * : * : * : * : 1", "f")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        decode_dpomdp(b"a\nb\n", "f")


def test_memory_limit_refuses_from_header():
    """With max_memory, a header whose tables exceed it is refused before they are built,
    naming the sizes, the estimate and the limit."""
    big = HEAD.replace("states: s0 s1", "states: 5000").replace(
        "start:\n0.25 0.75", "start: uniform"
    )
    with pytest.raises(MemoryLimitError, match=r"5000 states.*needs about .* GiB.*1.0 MiB"):
        loads_dpomdp(big + BODY, max_memory=2**20)
