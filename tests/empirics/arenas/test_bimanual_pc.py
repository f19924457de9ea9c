"""Tests of the coupling knob ``backdrive`` and the paper's partial arena ``bimanual_pc``."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from empirics import arenas
from empirics.arenas import bimanual


def test_registry_ends_of_the_knob():
    """``bimanual_pc`` is the non-backdrivable end (0), ``bimanual`` the backdrivable one (1)."""
    assert arenas.default_config("bimanual_pc").backdrive == 0.0
    assert arenas.default_config("bimanual").backdrive == 1.0


def test_spec_is_unchanged_but_for_the_knob():
    """Every quantity ``arena spec`` lists (widths, horizon, tolerances, rewards, blind mask)
    is the same on both ends of the knob."""
    a = arenas.load("bimanual").spec()
    b = arenas.load("bimanual_pc").spec()
    assert a.pop("backdrive") == 1.0 and b.pop("backdrive") == 0.0
    assert a == b


@pytest.mark.parametrize("value", [-0.1, 1.5, float("nan")])
def test_backdrive_outside_the_unit_interval_is_refused(value):
    """A backdrive outside [0, 1] is a configuration error naming the field."""
    with pytest.raises(ValueError, match="backdrive"):
        arenas.load("bimanual", backdrive=value)


def test_free_hand_step_is_mujocos_servo_step_without_contact():
    """With contacts disabled, one MuJoCo step of the hands equals :class:`FreeHands` step
    (position servo, joint damping, armature, gravity compensated, explicit Euler)."""
    env = arenas.load("bimanual")
    m = mujoco.MjModel.from_xml_path(str(bimanual.XML_PATH))
    m.opt.timestep = env.config.timestep
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    d = mujoco.MjData(m)
    d.qvel[6:12] = [0.1, -0.2, 0.05, 0.0, 0.3, -0.1]
    d.ctrl[:] = [0.01, 0.02, -0.01, 0.03, -0.02, 0.0]
    q, v = d.qpos[7:13].copy(), d.qvel[6:12].copy()
    mujoco.mj_step(m, d)
    hands = bimanual.FreeHands.from_model(m, slice(6, 12))
    q_free, v_free = hands.step(q, v, d.ctrl.astype(np.float32))
    np.testing.assert_allclose(np.asarray(v_free), d.qvel[6:12], rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(np.asarray(q_free), d.qpos[7:13], rtol=1e-5, atol=1e-7)


@pytest.mark.slow
def test_non_backdrivable_receiver_history_is_the_same_for_every_target():
    """At backdrive 0 the blind receiver's observation history under a fixed probe is bit for
    bit the same whatever the target (the contact discloses nothing); at backdrive 1 the
    histories of different targets differ (the old construction discloses it)."""
    import jax

    from empirics.analysis import disclosure

    for name, same in (("bimanual_pc", True), ("bimanual", False)):
        env = arenas.load(name, horizon=30)
        probes = disclosure.probe_family(env)[:2]
        for run in disclosure.probe_histories(env, probes, jax.random.key(0), 24, stride=1):
            by_target = [run["history"][run["target"] == k] for k in range(4)]
            assert all(len(h) for h in by_target)
            first = by_target[0][0]
            identical = all(np.array_equal(h, np.broadcast_to(first, h.shape)) for h in by_target)
            assert identical is same, name


@pytest.mark.slow
def test_informed_team_carries_the_bar_with_non_backdrivable_arms():
    """The informed scripted team still succeeds at backdrive 0 (friction carries the bar)."""
    import jax

    from empirics import scripted

    env = arenas.load("bimanual_pc")
    out = scripted.evaluate(env, scripted.informed_policy(env), jax.random.key(1), 16)
    assert float(np.mean(np.asarray(out["success"]))) >= 0.9
