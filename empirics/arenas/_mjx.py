"""Small MJX helpers shared by the arenas: model loading, the control step, geometry.

Everything here is a pure function; the arena classes hold the compiled models.
"""

from __future__ import annotations

import contextlib
import io
from pathlib import Path

import jax
import jax.numpy as jnp
import mujoco

# mujoco.mjx prints "Failed to import warp" (an optional backend never used here) on stdout
with contextlib.redirect_stdout(io.StringIO()):
    from mujoco import mjx

#: folder of the arenas' MJCF files
XML_DIR = Path(__file__).resolve().parent / "xmls"


def check_config(cfg, positive: tuple[str, ...]) -> None:
    """The checks every arena configuration shares: four hidden values, the named fields
    strictly positive, at least one substep and one control step."""
    if cfg.n_targets != 4:
        raise ValueError(f"the hidden variable has four values; got n_targets={cfg.n_targets}")
    for name in positive:
        if getattr(cfg, name) <= 0:
            raise ValueError(f"{name} must be positive, got {getattr(cfg, name)}")
    if cfg.substeps < 1 or cfg.horizon < 1:
        raise ValueError("substeps and horizon must be >= 1")


def load_model(
    xml_path: Path | str, *, timestep: float, iterations: int, ls_iterations: int
) -> mujoco.MjModel:
    """Compile an MJCF file and impose the configuration's integrator settings.

    The XML carries the same values for readability, but the configuration is authoritative:
    ``opt.timestep`` and the solver iteration counts are overwritten from it here.
    """
    if timestep <= 0:
        raise ValueError(f"timestep must be positive, got {timestep}")
    if iterations < 1 or ls_iterations < 1:
        raise ValueError(f"solver iterations must be >= 1, got {iterations} and {ls_iterations}")
    model = mujoco.MjModel.from_xml_path(str(xml_path))
    model.opt.timestep = timestep
    model.opt.iterations = iterations
    model.opt.ls_iterations = ls_iterations
    return model


def to_mjx(model: mujoco.MjModel) -> mjx.Model:
    """Place the model on the default device with the JAX implementation of MJX."""
    return mjx.put_model(model, impl="jax")


def control_step(mx: mjx.Model, data: mjx.Data, ctrl: jax.Array, substeps: int) -> mjx.Data:
    """Hold ``ctrl`` for ``substeps`` physics steps (one control period)."""
    data = data.replace(ctrl=ctrl)
    return jax.lax.fori_loop(0, substeps, lambda _, d: mjx.step(mx, d), data)


def roll_pitch(quat: jax.Array) -> tuple[jax.Array, jax.Array]:
    """Roll (about x) and pitch (about y) of a unit quaternion ``(w, x, y, z)``.

    Tait-Bryan z-y-x angles: ``roll = atan2(2(wx + yz), 1 - 2(x^2 + y^2))`` and
    ``pitch = asin(2(wy - zx))``; for the identity both are 0.
    """
    w, x, y, z = quat[0], quat[1], quat[2], quat[3]
    roll = jnp.arctan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    pitch = jnp.arcsin(jnp.clip(2.0 * (w * y - z * x), -1.0, 1.0))
    return roll, pitch


def ring_points(radius: float, n: int) -> jax.Array:
    """``float32[n, 2]``: the ``n`` target points on a ring, at angles ``pi/4 + 2 pi k / n``.

    For ``n = 4`` these are the centres of the four quadrants, so adjacent points are
    ``radius * sqrt(2)`` apart.
    """
    angles = jnp.pi / 4 + 2 * jnp.pi * jnp.arange(n) / n
    return (radius * jnp.stack([jnp.cos(angles), jnp.sin(angles)], axis=-1)).astype(jnp.float32)


def one_hot(index: jax.Array, n: int) -> jax.Array:
    return jax.nn.one_hot(index, n, dtype=jnp.float32)


def layout_width(layout: tuple[tuple[str, int], ...]) -> int:
    """Total width of an observation layout ``((segment name, width), ...)``."""
    return int(sum(width for _, width in layout))


def layout_slices(layout: tuple[tuple[str, int], ...]) -> dict[str, slice]:
    """Segment name -> slice of the observation vector."""
    out, start = {}, 0
    for name, width in layout:
        out[name] = slice(start, start + width)
        start += width
    return out
