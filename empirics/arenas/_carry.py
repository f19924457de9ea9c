"""What the two object-carrying arenas (bimanual, bi-humanoid) share: one reward, latching and
termination rule, and the blind-mask helper.

Per control step, with ``d`` the object's distance to the target and ``z`` its lift::

    r = progress_reward (d_prev - d) + lift_reward (z - z_prev) - step_cost
        + success_reward [success first attained] - drop_penalty [dropped]

Success is latched on first attainment and paid once; a drop in the step that also succeeds
does not count; the episode ends on success, a drop, or the horizon. A subclass supplies
``control`` (servo targets from actions), ``_progress`` (distance, height), ``outcome``
(reached, dropped) and ``_observe``.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from empirics.arenas import _mjx
from empirics.arenas.base import MultiAgentArena, State


def blind_indices(layout, segments) -> tuple[int, ...]:
    """Observation indices covered by the named segments of a layout."""
    slices = _mjx.layout_slices(layout)
    return tuple(i for name in segments for i in range(slices[name].start, slices[name].stop))


def carry_metrics(success, dropped, terms, distance) -> dict[str, jax.Array]:
    """``success``, ``drop``, ``distance`` and every reward term as ``reward/<term>``."""
    f = jnp.float32
    out = {"success": success.astype(f), "drop": dropped.astype(f), "distance": distance}
    out.update({f"reward/{k}": v.astype(f) for k, v in terms.items()})
    return out


class CarryArena(MultiAgentArena):
    """An arena whose team carries one object to a hidden target (see the module docstring)."""

    def _step(self, state: State, actions: dict[str, jax.Array]) -> State:
        cfg = self.config
        prev = state.pipeline_state
        data = _mjx.control_step(self.mx, prev, self.control(prev.ctrl, actions), cfg.substeps)
        return self._finish(state, data)

    def _finish(self, state: State, data) -> State:
        """Reward, termination and observation of a new physics state (after a step)."""
        cfg = self.config
        info = dict(state.info)
        info["step"] = state.info["step"] + 1
        distance, height = self._progress(data, info)
        reached, dropped = self.outcome(data, info)
        dropped = dropped & ~reached
        first = reached & ~state.info["success"]
        success = state.info["success"] | reached
        terms = {
            "progress": cfg.progress_reward * (state.info["distance"] - distance),
            "lift": cfg.lift_reward * (height - state.info["height"]),
            "step_cost": jnp.asarray(-cfg.step_cost, jnp.float32),
            "success": cfg.success_reward * first.astype(jnp.float32),
            "drop": -cfg.drop_penalty * dropped.astype(jnp.float32),
        }
        reward = sum(terms.values()).astype(jnp.float32)
        info.update(success=success, distance=distance, height=height)
        done = success | dropped | (info["step"] >= cfg.horizon)
        return State(
            pipeline_state=data,
            obs=self._observe(data, info),
            reward={a: reward for a in self.agents},
            done=done,
            metrics=carry_metrics(success, dropped, terms, distance),
            info=info,
        )
