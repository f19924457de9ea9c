"""Tests of the experiment specs."""

from __future__ import annotations

import pytest

from empirics.experiments import specs as S


def test_main_spec_matches_paper_design():
    """The main table trains the paper's 3 arenas (the partial one non-backdrivable) x 4
    conditions x 25 paired seeds at 15M steps."""
    main = S.SPECS["main"]
    assert main.arenas == S.PAPER_ARENAS == ("uav_ugv", "bimanual_pc", "bihumanoid")
    assert S.PARTIAL == "bimanual_pc" and S.LEGACY_PARTIAL == "bimanual"
    assert set(main.conditions) == {"oracle", "engineered", "vq_k4", "silence"}
    assert main.seeds == tuple(range(25)) and main.steps == 15_000_000
    jobs = main.jobs()
    assert len(jobs) == 300 == len({j.key for j in jobs})
    blind = {j.arena: dict(j.arena_overrides) for j in jobs}
    assert blind[S.PARTIAL] == {"partner_blind": True}
    assert blind["bihumanoid"] == {"partner_blind": True}
    assert blind["uav_ugv"] == {}


def test_every_paper_spec_present():
    """Each table/figure/condition the issue lists has a spec with the named conditions."""
    assert set(S.SPECS["baselines"].all_conditions) >= {
        "vq_k4",
        "rial",
        "stdru_b2",
        "dru_b2",
        "eccles",
        "ae_grounding",
        "ib_vq",
    }
    assert S.SPECS["baselines"].arenas == ("uav_ugv",)
    assert S.SPECS["estimator"].conditions == ("rial", "stdru_b2")
    assert S.SPECS["estimator"].arenas == (S.PARTIAL,)
    assert dict(S.SPECS["warmstart"].trainer)["warm_start"] == "main/engineered"
    assert dict(S.SPECS["mappo"].trainer) == {"critic": "mappo"}
    assert set(S.SPECS["rate_sweep"].all_conditions) >= {"vq_k2", "vq_k4", "vq_k8", "vq_k16"}
    open_ = S.SPECS["open_channel"]
    assert all(dict(j.arena_overrides) == {"partner_blind": False} for j in open_.jobs())


def test_partial_arena_specs_train_the_non_backdrivable_construction():
    """Every spec on the partially coupled arena trains PARTIAL; the earlier backdrivable
    construction stays a known arena (its records are read) that no spec trains again."""
    assert set(S.ARENAS) == set(S.PAPER_ARENAS) | {"uav_ugv_balanced", S.LEGACY_PARTIAL}
    assert S.ARENA_LABELS[S.PARTIAL] == "partial" and set(S.ARENA_LABELS) == set(S.ARENAS)
    trained = {a for spec in S.SPECS.values() for a in spec.arenas}
    assert S.LEGACY_PARTIAL not in trained
    partial = [n for n, spec in S.SPECS.items() if S.PARTIAL in spec.arenas]
    assert set(partial) >= {"main", "estimator", "warmstart", "mappo", "rate_sweep"}


def test_borrowed_conditions_are_trained_by_the_lender():
    """Every borrowed condition is trained by the lending spec on each borrowing arena."""
    for spec in S.SPECS.values():
        for condition, lender in spec.borrows:
            src = S.SPECS[lender]
            assert condition in src.conditions
            assert set(spec.arenas) <= set(src.arenas)
            assert set(spec.seeds) <= set(src.seeds)
            for a in spec.arenas:
                assert dict(src.arena_overrides.get(a, ())) == dict(spec.arena_overrides.get(a, ()))


@pytest.mark.slow  # imports the channel registry, hence JAX (seconds)
def test_condition_names_match_channel_registry():
    """Every condition a spec names is a registered channel condition."""
    from empirics.channels import registry

    assert set(S.CONDITIONS) <= set(registry.names())


def test_config_hash_is_seed_free_and_condition_sensitive():
    """Seeds of one group share a config hash; different conditions do not."""
    jobs = S.SPECS["main"].jobs()
    by = {}
    for j in jobs:
        by.setdefault(j.group, set()).add(j.config_hash())
    assert all(len(v) == 1 for v in by.values())
    assert len({next(iter(v)) for v in by.values()}) == len(by)


def test_bad_specs_rejected():
    """Unknown arenas/conditions, repeated seeds and train-and-borrow clashes raise."""
    with pytest.raises(ValueError, match="unknown arena"):
        S.Spec("x", "", ("mars",), ("vq_k4",))
    with pytest.raises(ValueError, match="unknown condition"):
        S.Spec("x", "", ("uav_ugv",), ("vq_k5",))
    with pytest.raises(ValueError, match="distinct"):
        S.Spec("x", "", ("uav_ugv",), ("vq_k4",), seeds=(0, 0))
    with pytest.raises(ValueError, match="both trained and borrowed"):
        S.Spec("x", "", ("uav_ugv",), ("vq_k4",), borrows=(("vq_k4", "main"),))
    with pytest.raises(ValueError, match="unknown spec"):
        S.get_spec("nope")
    with pytest.raises(ValueError, match="channel_overrides must be"):
        S.Spec("x", "", ("uav_ugv",), ("vq_k4",), trainer=(("channel_overrides", "letters"),))
    warm = ("warm_start", "main/engineered")
    for trainer, message in [
        ((("warm_fresh", ("log_std",)),), "warm_fresh needs a warm_start"),
        ((warm, ("warm_fresh", ("motor",))), r"unknown part\(s\) \['motor'\]"),
        ((warm, ("warm_fresh", "log_std")), "a list of part names"),
        ((warm, ("warm_fresh", ("log_std", "critics"))), "list warm_fresh sorted"),
    ]:
        with pytest.raises(ValueError, match=message):
            S.Spec("x", "", ("bimanual",), ("vq_k4",), trainer=trainer)


def test_letters_warm_start_differs_from_the_warm_start_only_by_its_codebook():
    """warmstart_letters is the warm start (same arena, source, seeds, borrowed references)
    with the channel's codebook started at the engineered letters; its hash is its own."""
    ws, wl = S.SPECS["warmstart"], S.SPECS["warmstart_letters"]
    assert (wl.arenas, wl.conditions, wl.seeds, wl.steps) == (
        ws.arenas, ws.conditions, ws.seeds, ws.steps)  # fmt: skip
    assert dict(wl.arena_overrides) == dict(ws.arena_overrides) and wl.borrows == ws.borrows
    extra = dict(wl.trainer)
    assert extra.pop("channel_overrides") == (("init_codebook", "letters"),)
    assert extra == dict(ws.trainer)
    assert wl.jobs()[0].config_hash() != ws.jobs()[0].config_hash()


@pytest.mark.parametrize("name, part", [("warmstart_fresh_receiver", "receiver"),
                                        ("warmstart_fresh_sender", "sender")])  # fmt: skip
def test_fresh_agent_controls_differ_from_the_warm_start_only_by_that_agent(name, part):
    """Each control is the warm start (arena, source, seeds, borrowed references) with one
    agent taken fresh; its hash is its own."""
    ws, ctl = S.SPECS["warmstart"], S.SPECS[name]
    assert (ctl.arenas, ctl.conditions, ctl.seeds, ctl.steps, ctl.borrows) == (
        ws.arenas, ws.conditions, ws.seeds, ws.steps, ws.borrows)  # fmt: skip
    extra = dict(ctl.trainer)
    assert extra.pop("warm_fresh") == (part,)
    assert extra == dict(ws.trainer)
    assert ctl.jobs()[0].config_hash() != ws.jobs()[0].config_hash()


def test_coupling_sweep_trains_each_knob_value_of_the_partial_arena():
    """The coupling sweep is >= 4 knob values from the paper's arena (backdrive 0) to the
    backdrivable construction (1), increasing; each is a spec on PARTIAL with that backdrive,
    the sweep's one encoder noise and the blind receiver, training engineered, vq_k4 and
    silence at the paper's 25 seeds x 15 M steps; their ledger keys are distinct."""
    knob = S.COUPLING_BACKDRIVE
    assert len(knob) >= 4 and knob[0] == 0.0 and knob[-1] == 1.0
    assert list(knob) == sorted(set(knob))
    assert S.COUPLING_NOISE > 0
    names = S.SWEEPS["coupling"]
    assert names == tuple(S.coupling_spec_name(b) for b in knob)
    keys = set()
    for b, name in zip(knob, names):
        spec = S.SPECS[name]
        assert spec.arenas == (S.PARTIAL,)
        assert spec.conditions == ("engineered", "vq_k4", "silence")
        assert spec.seeds == S.PAPER_SEEDS and spec.steps == S.PAPER_STEPS
        over = {"partner_blind": True, "backdrive": b, "proprio_noise": S.COUPLING_NOISE}
        assert all(dict(j.arena_overrides) == over for j in spec.jobs())
        keys |= {j.key for j in spec.jobs()}
    assert len(keys) == 3 * 25 * len(knob)


@pytest.mark.parametrize("bad", [-0.1, 1.5, 1e-9])
def test_coupling_spec_name_refuses_values_it_cannot_name(bad):
    """A knob value outside [0, 1], or one too small for eight decimals, is refused."""
    with pytest.raises(ValueError, match="backdrive"):
        S.coupling_spec_name(bad)


def test_every_coupling_knob_value_was_measured_before_training():
    """Each knob value of the sweep has its disclosure in results/disclosure.json, measured
    on exactly its arena configuration (backdrive and noise), and the measured bits rise
    along the knob from the paper's arena (upper bound <= 0.1 bits) upward."""
    import json
    from pathlib import Path

    from empirics.analysis.coupling_section import matching_measurement

    path = Path(__file__).resolve().parents[3] / "results" / "disclosure.json"
    meas = json.loads(path.read_text())["measurements"]
    bits = []
    for name in S.SWEEPS["coupling"]:
        over = dict(S.SPECS[name].arena_overrides[S.PARTIAL])
        found = matching_measurement(meas, S.PARTIAL, over)
        assert found is not None, name
        bits.append(found[1])
    assert bits[0]["ci95"][1] <= 0.1
    assert [b["bits"] for b in bits] == sorted(b["bits"] for b in bits)


def test_sweep_plan_takes_the_coupling_sweep_by_name(tmp_path, capsys):
    """``sweep plan --spec coupling`` plans every job of every knob value's spec."""
    import json

    from empirics.cli import main

    (tmp_path / "l.jsonl").touch()
    args = ["sweep", "plan", "--ledger", str(tmp_path / "l.jsonl"), "--spec", "coupling"]
    assert main([*args, "--steps-per-s", "1e6", "--json"]) == 0
    chunks = json.loads(capsys.readouterr().out)
    planned = {(c["spec"], c["condition"], s) for c in chunks for s in c["seeds"]}
    expected = {(j.spec, j.condition, j.seed) for n in S.SWEEPS["coupling"]
                for j in S.SPECS[n].jobs()}  # fmt: skip
    assert planned == expected


def test_coupling_knob_values_are_the_evenly_spaced_choice_of_the_measurements():
    """The sweep's knob values are exactly what the spacing rule picks from the committed
    measurements at the sweep's noise (both ends and every interior value measured)."""
    import json
    from pathlib import Path

    from empirics.analysis.coupling_section import evenly_spaced_knob, knob_measurements

    path = Path(__file__).resolve().parents[3] / "results" / "disclosure.json"
    meas = json.loads(path.read_text())["measurements"]
    knob = [(b, e["bits"]) for b, _, e in knob_measurements(meas, S.COUPLING_NOISE)]
    chosen = evenly_spaced_knob(knob, len(S.COUPLING_BACKDRIVE) - 2)
    assert chosen == S.COUPLING_BACKDRIVE
