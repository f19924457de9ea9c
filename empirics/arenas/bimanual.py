"""The partially coupled arena: two arms carry one bar that they hold by friction alone.

Each arm ends in a spherical hand on three slide joints (a Cartesian arm) driven by
position servos. The bar is a free cylinder along ``y`` squeezed between the hands: the
servo targets sit ``preload`` inward of the bar's end faces, and the scene is settled for
``settle_steps`` physics steps before control starts, so an episode begins with the bar
already gripped. Nothing but friction at the two hand-bar contacts carries the bar, so the
grip can be lost (a drop).

The left arm (agent 0, the sender) sees the target, one of four points on a ring of radius
``ring_radius`` around the bar's start (angles ``pi/4 + k pi/2``); the right arm (agent 1,
the receiver) must move with it. Success: the bar centre is at height ``>= lift`` and within
``tolerance`` of the target in ``xy``. Drop: the bar centre is more than ``drop_slip`` from
the midpoint of the hands.

Actions are hand velocity commands: each control step moves the hand's servo targets by
``hand_speed * substeps * timestep * a`` (clipped to the workspace).

Reward (team), with ``d`` the bar-target ``xy`` distance and ``h = min(z_bar, lift)``::

    r = progress_reward (d_prev - d) + lift_reward (h - h_prev) - step_cost
        + success_reward [success first attained] - drop_penalty [drop]

Observations (message slots last)::

    sender   (29): own hand pos 3, own hand vel 3, bar pos 3, bar vel 3, tilt 1,
                   partner hand pos 3, target one-hot 4, clock 1, msg 8
    receiver (25): own hand pos 3, own hand vel 3, bar pos 3, bar vel 3, tilt 1,
                   partner hand pos 3, clock 1, msg 8

With ``partner_blind`` (default on) the receiver's bar pose, bar velocity, tilt and
partner-hand coordinates (10 of its 17 non-message coordinates) are zeroed; widths do not
change. ``partner_blind=False`` is the open-channel condition.

The coupling knob, ``backdrive`` (``beta`` in [0, 1]): how far the contact forces of the shared
bar move the arms' own joints. A hand's slide joints respond to their own servo with their true
inertia ``M`` and to a contact force ``f`` as if their inertia were ``M / beta``::

    M a = kp (c - (1 - beta) delta - q) - b v + beta f        (per joint, explicit Euler)

with ``c`` the servo target the actions drive, ``b`` the joint damping and ``delta`` the servo
deflection the settled grip leaves (target minus hand position after settling), so every
``beta`` rests at the settled grip. Each physics step is MJX's step on a model whose hand
joints carry the inertia ``M / beta``, corrected by the difference between the hands' free
servo step at inertia ``M`` and at ``M / beta`` (:func:`backdriven_substeps`). ``beta = 1``
is a fully backdrivable compliant servo arm, the construction the ``bimanual`` records were
trained on (MJX's step unmodified); ``beta = 0`` is a non-backdrivable arm -- a geared,
position-controlled arm whose transmission sends contact loads to its base -- whose joints
follow their own servo alone while the contact solver sees them as immovable walls
(inertia ``RIGID_INERTIA_FACTOR M``). The bar feels the contact forces at every ``beta``: the
arms still interact through the object by friction alone, but at ``beta = 0`` the receiver's
proprioception, its only unmasked physical signal, is a function of its own commands, so the
contact does not disclose the target -- the paper's specification of its partially coupled
arena. Why this mechanism: a stiffer servo only shrinks the contact deflection ``F / kp``,
which stays readable in noise-free proprioception at every finite stiffness (and MJX's
explicit step goes unstable near ``kp`` 1e5 at the 5 ms step), while non-backdrivability
removes the path itself and leaves every quantity of the task (widths, horizon, tolerances,
rewards, blind mask) as it is. Keeping the solver's hand inertia at ``M`` while discarding the
hand's contact response would not do: the solver then shares each friction impulse with a
hand that never moves, and the bar creeps out of the grip. ``empirics.arenas.bimanual_pc``
registers ``beta = 0`` as the paper's arena; ``bimanual`` keeps ``beta = 1``.

Packing (``empirics.ppo.packing``): ``backdrive`` below 1 and ``proprio_noise`` are data to
the compiled step, so jobs that differ only in them train in one program. A packed seed
carries what its arena alone derives from its values when built -- the solver's hand armature
(``mx.dof_armature``), the settled state, the loaded hands' inverse inertia, whether the
contact share is added (``beta > 0``) and the noise scales -- so its step is the step of its
own arena. ``beta = 1`` runs MJX's unmodified step, another program: it packs with no
``beta < 1``.

Proprioceptive noise, ``proprio_noise`` (``sigma``, metres; default 0, the noise-free arena):
the receiver reads its own hand through encoders, not exactly. With it, the receiver's
hand-position and hand-velocity readings at every control step ``t`` (reset is ``t = 0``) are::

    p_hat_t = p_t + sigma e_t,    v_hat_t = v_t + (sqrt(2) sigma / dt_c) e'_t,
    e_t, e'_t ~ N(0, I_3) independent across coordinates, steps and episodes,

with ``dt_c = substeps * timestep`` the control period. The velocity std is that of a
finite-difference estimate ``(p_hat_t - p_hat_{t-1}) / dt_c`` from two independent position
readings one control period apart (its lag-one correlation is not modelled: each step's draws
are fresh). The draws come from the environment's own key: ``e`` and ``e'`` of step ``t`` are
``normal(fold_in(fold_in(info["key"], NOISE_STREAM), t))`` -- ``fold_in`` consumes no key, so
the key that ``step`` splits for the auto-reset is used once, and the noise is fresh at every
step even where a caller advances the physics with ``_step`` and never splits the key. Only the
receiver's own proprioception is perturbed: the sender's observation, the receiver's clock and
message slots, the coordinates ``partner_blind`` zeroes (they stay exactly 0), the physics and
the reward are unchanged bit for bit, and ``sigma = 0`` draws nothing and is bit for bit the
noise-free arena. Why this noise: at any ``beta > 0`` the noise-free receiver's history is a
deterministic, target-dependent function of the contact, so the disclosure meter reads the
full ``log2 4`` bits however small ``beta`` is; a real arm's encoders and velocity estimate
bury a contact deflection of order ``beta F / kp`` once it falls below their noise, which
turns the knob into a continuous one. A realistic level: a linear axis's encoder resolves
about 1-5 um, and a hand position computed through a revolute arm's joint encoders (17-bit,
about 5e-5 rad, over links of about 0.5 m) and its backlash and link compliance is good to
tens of um to a few tenths of a mm (the repeatability of collaborative arms is quoted at
0.03-0.1 mm); ``sigma`` of order 1e-4 m is in that range.
"""

from __future__ import annotations

import dataclasses
import math
from typing import ClassVar

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from empirics.arenas import _mjx
from empirics.arenas._carry import CarryArena, blind_indices, carry_metrics
from empirics.arenas.base import MESSAGE_SLOTS, State

XML_PATH = _mjx.XML_DIR / "bimanual.xml"

_SHARED = (
    ("hand_pos", 3),
    ("hand_vel", 3),
    ("bar_pos", 3),
    ("bar_vel", 3),
    ("tilt", 1),
    ("partner_hand", 3),
)
SENDER_LAYOUT = _SHARED + (("target", 4), ("clock", 1), ("message", MESSAGE_SLOTS))
RECEIVER_LAYOUT = _SHARED + (("clock", 1), ("message", MESSAGE_SLOTS))
#: receiver segments zeroed by ``partner_blind``
BLIND_SEGMENTS = ("bar_pos", "bar_vel", "tilt", "partner_hand")
#: the receiver's proprioception, the segments ``proprio_noise`` perturbs (in this order)
PROPRIO_SEGMENTS = ("hand_pos", "hand_vel")


@dataclasses.dataclass(frozen=True)
class BimanualConfig:
    """Every quantity the partially coupled arena uses (lengths in m, times in s)."""

    timestep: float = 0.005
    substeps: int = 5
    horizon: int = 120
    n_targets: int = 4
    ring_radius: float = 0.22
    tolerance: float = 0.07
    lift: float = 0.16
    bar_height: float = 0.06
    preload: float = 0.02
    settle_steps: int = 40
    hand_speed: float = 0.4
    workspace: float = 0.5
    drop_slip: float = 0.05
    success_reward: float = 1.0
    progress_reward: float = 1.2
    lift_reward: float = 0.6
    step_cost: float = 0.004
    drop_penalty: float = 0.25
    partner_blind: bool = True
    iterations: int = 2
    ls_iterations: int = 4
    #: how far contact forces move the arms' joints: 1 backdrivable, 0 not (module docstring)
    backdrive: float = 1.0
    #: std (m) of the receiver's hand-position reading; its velocity reading's std is
    #: sqrt(2) proprio_noise / (substeps timestep) (module docstring); 0 reads exactly
    proprio_noise: float = 0.0

    #: fields the compiled step reads as data (:meth:`packable`; ``empirics.ppo.packing``)
    PACKABLE: ClassVar[tuple[str, ...]] = ("backdrive", "proprio_noise")

    def __post_init__(self):
        _mjx.check_config(self, ("timestep", "ring_radius", "tolerance", "hand_speed", "drop_slip"))
        if self.preload < 0 or self.settle_steps < 0:
            raise ValueError("preload and settle_steps must be >= 0")
        if not 0.0 <= self.backdrive <= 1.0:
            raise ValueError(f"backdrive must be in [0, 1], got {self.backdrive}")
        if not (math.isfinite(self.proprio_noise) and self.proprio_noise >= 0.0):
            raise ValueError(f"proprio_noise must be finite and >= 0, got {self.proprio_noise}")

    def packable(self) -> tuple[str, ...]:
        """The :data:`PACKABLE` fields that may vary within one program at these values:
        ``backdrive`` only below 1 (at 1 the step is MJX's own, another program).

        >>> BimanualConfig(backdrive=0.0).packable(), BimanualConfig().packable()
        (('backdrive', 'proprio_noise'), ('proprio_noise',))
        """
        return tuple(f for f in self.PACKABLE if f != "backdrive" or self.backdrive < 1.0)


def default_config() -> BimanualConfig:
    return BimanualConfig()


@dataclasses.dataclass(frozen=True)
class FreeHands:
    """The hands' own servo dynamics, read from the compiled model (per slide joint).

    ``kp`` the position-servo gain, ``damping`` the joint damping, ``inv_mass`` the inverse of
    the joint's diagonal inertia (body mass plus armature; the hands' trees are separate from
    the bar's, so the mass matrix is block diagonal there), ``dt`` the physics timestep.
    """

    kp: jax.Array
    damping: jax.Array
    inv_mass: jax.Array
    dt: float

    @classmethod
    def from_model(cls, m: mujoco.MjModel, dofs: slice) -> FreeHands:
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        full = np.zeros((m.nv, m.nv))
        mujoco.mj_fullM(m, d, full)
        block = full[dofs, :]
        diag = np.diag(full)[dofs]
        rest = np.delete(block, np.arange(m.nv)[dofs], axis=1)
        if np.any(rest != 0) or np.any(block[:, dofs] != np.diag(diag)):
            raise ValueError("the hands' joints must have a diagonal inertia of their own")
        gain, bias = m.actuator_gainprm[:, 0], m.actuator_biasprm[:, :3]
        if not (np.allclose(bias[:, 0], 0) and np.allclose(bias[:, 1], -gain)):
            raise ValueError("the hands' actuators must be plain position servos")
        if np.any(bias[:, 2] != 0):
            raise ValueError("the hands' servos must carry no velocity gain (kv = 0)")
        as32 = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        return cls(as32(gain), as32(m.dof_damping[dofs]), as32(1.0 / diag), float(m.opt.timestep))

    def scaled(self, factor: float) -> FreeHands:
        """The same servos on joints whose inertia is ``factor`` times larger."""
        return dataclasses.replace(self, inv_mass=self.inv_mass / factor)

    def step(self, q: jax.Array, v: jax.Array, target: jax.Array) -> tuple[jax.Array, jax.Array]:
        """One explicit-Euler step of the unloaded hands: ``(q', v')``."""
        a = (self.kp * (target - q) - self.damping * v) * self.inv_mass
        v_next = v + self.dt * a
        return q + self.dt * v_next, v_next


def backdriven_substeps(
    mx,
    data,
    target: jax.Array,
    own: FreeHands,
    loaded: FreeHands | None,
    substeps: int,
    share: jax.Array | None = None,
):
    """``substeps`` physics steps in which contacts move the hands only by a fraction ``beta``.

    ``target`` is the servo target held over the control period (``ctrl`` during the steps).
    ``mx`` gives each hand joint the inertia ``M / beta`` (``loaded``'s), so a contact force
    ``f`` changes its velocity by ``beta dt f / M``: MJX's step minus ``loaded``'s free step
    is that contact share, and it is added to ``own``'s free step (true inertia ``M``). With
    ``loaded = None`` (``beta = 0``) the hands take ``own``'s free step alone, computed from
    their own previous state and ``target`` only -- bit for bit independent of the bar --
    while ``mx`` carries a very large hand inertia so the contact solver treats the hands as
    the immovable walls they are.

    ``share`` (a traced 0 or 1, packed programs) multiplies the contact share: 0 adds exactly
    nothing to ``own``'s free step, so one program steps ``beta = 0`` and ``beta > 0`` alike.
    """
    qs, vs = _HAND_QPOS, _HAND_QVEL

    def one(_, d):
        q, v = d.qpos[qs], d.qvel[vs]
        nxt = _mjx.mjx.step(mx, d)
        q_new, v_new = own.step(q, v, target)
        if loaded is not None:
            q_l, v_l = loaded.step(q, v, target)
            dq, dv = nxt.qpos[qs] - q_l, nxt.qvel[vs] - v_l
            if share is not None:
                dq, dv = share * dq, share * dv
            q_new = q_new + dq
            v_new = v_new + dv
        return nxt.replace(qpos=nxt.qpos.at[qs].set(q_new), qvel=nxt.qvel.at[vs].set(v_new))

    return jax.lax.fori_loop(0, substeps, one, data.replace(ctrl=target))


#: hand inertia the contact solver sees at ``backdrive = 0``, as a multiple of the true one
RIGID_INERTIA_FACTOR = 1.0e4


#: the stream of the environment's key that the receiver's proprioceptive noise is drawn from
NOISE_STREAM = 0x6E6F6973


def proprio_noise_scale(cfg: BimanualConfig) -> np.ndarray:
    """``float32[6]``: the reading-noise std of the receiver's :data:`PROPRIO_SEGMENTS`.

    ``proprio_noise`` on the hand position, ``sqrt(2) proprio_noise / (substeps timestep)`` on
    the hand velocity (the module docstring's finite-difference estimate):

    >>> [round(float(s), 6) for s in proprio_noise_scale(BimanualConfig(proprio_noise=1e-4))]
    [0.0001, 0.0001, 0.0001, 0.005657, 0.005657, 0.005657]
    """
    dt_c = cfg.substeps * cfg.timestep
    pos, vel = cfg.proprio_noise, math.sqrt(2.0) * cfg.proprio_noise / dt_c
    widths = dict(RECEIVER_LAYOUT)
    scale = [pos] * widths["hand_pos"] + [vel] * widths["hand_vel"]
    return np.asarray(scale, np.float32)


def noise_key(info) -> jax.Array:
    """The key of this step's proprioceptive noise: the episode's key, stream
    :data:`NOISE_STREAM`, step ``info["step"]`` (``fold_in`` consumes neither key)."""
    return jax.random.fold_in(jax.random.fold_in(info["key"], NOISE_STREAM), info["step"])


#: the hands' six slide joints in ``qpos`` and ``qvel`` (after the bar's free joint)
_HAND_QPOS = slice(7, 13)
_HAND_QVEL = slice(6, 12)


class Bimanual(CarryArena):
    """The partially coupled bimanual arena (see the module docstring)."""

    agents = ("left", "right")
    registry_name = "bimanual"
    target_segment = "target"
    #: the lift requirement is measured from the height where control starts (else absolute)
    lift_above_start = False
    sender_layout = SENDER_LAYOUT
    receiver_layout = RECEIVER_LAYOUT
    blind_zeroed = blind_indices(RECEIVER_LAYOUT, BLIND_SEGMENTS)

    def __init__(self, config: BimanualConfig | None = None):
        super().__init__(config or default_config())
        cfg = self.config
        m = _mjx.load_model(
            XML_PATH,
            timestep=cfg.timestep,
            iterations=cfg.iterations,
            ls_iterations=cfg.ls_iterations,
        )
        self.targets = _mjx.ring_points(cfg.ring_radius, cfg.n_targets)
        for k, point in enumerate(np.asarray(self.targets)):
            gid = m.geom(f"target{k}").id
            m.geom_pos[gid, :2] = point
            m.geom_size[gid, 0] = cfg.tolerance
        for body in ("bar", "hand_l", "hand_r"):
            m.body_pos[m.body(body).id, 2] = cfg.bar_height
        self.mj_model = m
        self._hand_home = np.stack(
            [m.body_pos[m.body("hand_l").id], m.body_pos[m.body("hand_r").id]]
        ).astype(np.float32)
        # the grip: servo targets `preload` inward of the contact positions, then settle
        d = mujoco.MjData(m)
        d.ctrl[:] = [0.0, cfg.preload, 0.0, 0.0, -cfg.preload, 0.0]
        mujoco.mj_forward(m, d)
        for _ in range(cfg.settle_steps):
            mujoco.mj_step(m, d)
        self.settled = {"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "ctrl": d.ctrl.copy()}
        #: servo target minus hand joint position once the grip has settled
        self._deflection = jnp.asarray(d.ctrl - d.qpos[_HAND_QPOS], jnp.float32)
        self._own_hands = FreeHands.from_model(m, _HAND_QVEL)
        self._loaded_hands = None
        if cfg.backdrive < 1.0:
            # the contact solver's hands: inertia M / beta (immovable walls at beta = 0)
            factor = 1.0 / cfg.backdrive if cfg.backdrive > 0 else RIGID_INERTIA_FACTOR
            inertia = 1.0 / np.asarray(self._own_hands.inv_mass, np.float64)
            m.dof_armature[_HAND_QVEL] += (factor - 1.0) * inertia
            if cfg.backdrive > 0:
                self._loaded_hands = self._own_hands.scaled(factor)
        mujoco.mj_forward(m, d)
        self.mx = _mjx.to_mjx(m)
        self._data0 = _mjx.mjx.put_data(m, d, impl="jax")
        self.bar_start = jnp.asarray(d.qpos[0:3], jnp.float32)
        #: hand positions when control starts (after settling), float32[2, 3]
        self.hand_start = self.hands(self._data0)
        lo = np.array([-cfg.workspace, -cfg.workspace, -cfg.bar_height + 0.03] * 2)
        hi = np.array([cfg.workspace, cfg.workspace, cfg.workspace] * 2)
        self._ctrl_lo, self._ctrl_hi = jnp.asarray(lo, jnp.float32), jnp.asarray(hi, jnp.float32)
        mask = np.ones(_mjx.layout_width(RECEIVER_LAYOUT), np.float32)
        if cfg.partner_blind:
            mask[list(self.blind_zeroed)] = 0.0
        self._receiver_mask = jnp.asarray(mask)
        #: receiver coordinates of its proprioception and their reading-noise std
        self.proprio_indices = blind_indices(RECEIVER_LAYOUT, PROPRIO_SEGMENTS)
        self._proprio_scale = jnp.asarray(proprio_noise_scale(cfg))
        #: whether observations draw noise (a packed program's noise scales are data: always)
        self._draws_noise = cfg.proprio_noise > 0
        #: a packed seed's backdrive data (None: the values this arena was built with)
        self._packed_backdrive = None

    # ----------------------------------------------------------------------------- sizes
    @property
    def observation_size(self) -> dict[str, int]:
        return {
            "left": _mjx.layout_width(SENDER_LAYOUT),
            "right": _mjx.layout_width(RECEIVER_LAYOUT),
        }

    @property
    def action_size(self) -> dict[str, int]:
        return {"left": 3, "right": 3}

    def spec(self) -> dict:
        """:meth:`MultiAgentArena.spec` and the receiver's ``proprio_noise`` (m)."""
        return {**super().spec(), "proprio_noise": float(self.config.proprio_noise)}

    # ----------------------------------------------------------------------------- geometry
    def hands(self, data) -> jax.Array:
        """``float32[2, 3]``: world positions of the left and right hands."""
        return jnp.reshape(data.qpos[7:13], (2, 3)) + self._hand_home

    @staticmethod
    def bar_pos(data) -> jax.Array:
        return data.qpos[0:3]

    @staticmethod
    def tilt(data) -> jax.Array:
        """Angle of the bar's axis above the horizontal (rad)."""
        w, x, y, z = data.qpos[3], data.qpos[4], data.qpos[5], data.qpos[6]
        return jnp.arcsin(jnp.clip(2.0 * (y * z + w * x), -1.0, 1.0))

    def _observe(self, data, info) -> dict[str, jax.Array]:
        cfg = self.config
        hands = self.hands(data)
        hand_vel = jnp.reshape(data.qvel[6:12], (2, 3))
        bar = jnp.concatenate([self.bar_pos(data), data.qvel[0:3], self.tilt(data)[None]])
        clock = jnp.reshape(info["step"] / cfg.horizon, (1,)).astype(jnp.float32)
        msg = jnp.zeros(MESSAGE_SLOTS, jnp.float32)
        target = _mjx.one_hot(info["hidden"], cfg.n_targets)
        sender = jnp.concatenate([hands[0], hand_vel[0], bar, hands[1], target, clock, msg])
        receiver = jnp.concatenate([hands[1], hand_vel[1], bar, hands[0], clock, msg])
        receiver = receiver * self._receiver_mask
        if self._draws_noise:  # sigma = 0 draws nothing: the noise-free arena bit for bit
            idx = jnp.asarray(self.proprio_indices)
            e = jax.random.normal(noise_key(info), (len(self.proprio_indices),), jnp.float32)
            receiver = receiver.at[idx].add(self._proprio_scale * e)
        return {"left": sender.astype(jnp.float32), "right": receiver.astype(jnp.float32)}

    def _progress(self, data, info):
        cfg = self.config
        bar = self.bar_pos(data)
        distance = jnp.linalg.norm(bar[:2] - info["target"])
        height = jnp.minimum(bar[2], cfg.lift)
        return distance, height

    def outcome(self, data, info) -> tuple[jax.Array, jax.Array]:
        """``(reached, dropped)`` of a physics state: the success and drop conditions."""
        cfg = self.config
        bar = self.bar_pos(data)
        distance = jnp.linalg.norm(bar[:2] - info["target"])
        reached = (bar[2] >= cfg.lift) & (distance <= cfg.tolerance)
        slip = jnp.linalg.norm(bar - jnp.mean(self.hands(data), axis=0))
        dropped = slip > cfg.drop_slip
        return reached, dropped

    # ----------------------------------------------------------------------------- dynamics
    def _reset(self, key: jax.Array) -> State:
        cfg = self.config
        k_next, k_hidden = jax.random.split(key)
        hidden = jax.random.randint(k_hidden, (), 0, cfg.n_targets, dtype=jnp.int32)
        target = self.bar_start[:2] + self.targets[hidden]
        data = self._data0.replace(
            mocap_pos=self._data0.mocap_pos.at[0].set(
                jnp.concatenate([target, jnp.array([cfg.lift], jnp.float32)])
            )
        )
        info = {
            "key": k_next,
            "step": jnp.zeros((), jnp.int32),
            "hidden": hidden,
            "success": jnp.zeros((), bool),
            "target": target,
        }
        distance, height = self._progress(data, info)
        info["distance"], info["height"] = distance, height
        zero = jnp.zeros((), jnp.float32)
        terms = dict.fromkeys(("progress", "lift", "step_cost", "success", "drop"), zero)
        return State(
            pipeline_state=data,
            obs=self._observe(data, info),
            reward={a: zero for a in self.agents},
            done=jnp.zeros((), bool),
            metrics=carry_metrics(info["success"], jnp.zeros((), bool), terms, distance),
            info=info,
        )

    def control(self, ctrl: jax.Array, actions: dict[str, jax.Array]) -> jax.Array:
        """New servo targets: the old ones moved by the clipped velocity commands."""
        cfg = self.config
        a = jnp.concatenate(
            [jnp.clip(actions["left"], -1.0, 1.0), jnp.clip(actions["right"], -1.0, 1.0)]
        )
        delta = cfg.hand_speed * cfg.substeps * cfg.timestep * a
        return jnp.clip(ctrl + delta, self._ctrl_lo, self._ctrl_hi)

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        """One control step; below ``backdrive = 1`` through :func:`backdriven_substeps`."""
        cfg = self.config
        packed = self._packed_backdrive
        if packed is None and cfg.backdrive == 1.0:
            return super()._step(state, actions)
        prev = state.pipeline_state
        ctrl = self.control(prev.ctrl, actions)
        target = ctrl - (1.0 - cfg.backdrive) * self._deflection
        if packed is None:
            loaded, share = self._loaded_hands, None
        else:
            loaded = dataclasses.replace(self._own_hands, inv_mass=packed["loaded_inv_mass"])
            share = packed["contact_share"]
        data = backdriven_substeps(
            self.mx, prev, target, self._own_hands, loaded, cfg.substeps, share
        )
        return self._finish(state, data.replace(ctrl=ctrl))

    # ----------------------------------------------------------------------------- packing
    def packed_data(self, field: str):
        """What a packed seed carries for ``field`` (``empirics.ppo.packing``): this arena's
        own derived arrays, so a seed bound to them steps as this arena does.

        ``backdrive``: the value, the solver's ``dof_armature``, the settled state, the
        loaded hands' inverse inertia (the true one at ``beta = 0``, where it is unused) and
        the contact share (``beta > 0``). ``proprio_noise``: the value and the noise scales.
        None for other fields (the configuration value alone)."""
        f32 = lambda x: jnp.asarray(x, jnp.float32)  # noqa: E731
        beta = self.config.backdrive
        if field == "backdrive":
            if beta == 1.0:
                raise ValueError("backdrive = 1 runs MJX's own step and packs with no beta < 1")
            loaded = self._loaded_hands or self._own_hands
            return {
                "value": f32(beta),
                "armature": self.mx.dof_armature,
                "data0": self._data0,
                "loaded_inv_mass": loaded.inv_mass,
                "contact_share": f32(self._loaded_hands is not None),
            }
        if field == "proprio_noise":
            return {"value": f32(self.config.proprio_noise), "scale": self._proprio_scale}
        return None

    def bind_packed(self, params) -> None:
        """Take a packed seed's data (:meth:`packed_data`) in place of this copy's own."""
        if "backdrive" in params:
            p = params["backdrive"]
            self._packed_backdrive = p
            self.mx = self.mx.replace(dof_armature=p["armature"])
            self._data0 = p["data0"]
        if "proprio_noise" in params:
            self._proprio_scale = params["proprio_noise"]["scale"]
            self._draws_noise = True

    # ----------------------------------------------------------------------------- channel hooks
    def scripted_symbol(self, state: State) -> jax.Array:
        return state.info["hidden"].astype(jnp.int32)

    def oracle_features(self, state: State) -> jax.Array:
        """The target's xy coordinates, padded with zeros to ``MESSAGE_SLOTS``."""
        t = state.info["target"].astype(jnp.float32)
        return jnp.zeros(MESSAGE_SLOTS, jnp.float32).at[: t.shape[-1]].set(t)
