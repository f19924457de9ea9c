"""Pictures of the arenas: a filmstrip of an informed scripted episode per arena.

Needs an OpenGL backend for ``mujoco.Renderer``: ``MUJOCO_GL=egl`` on a GPU machine, or on
a CPU machine ``apt-get install -y libosmesa6`` and ``MUJOCO_GL=osmesa``. MuJoCo reads the
variable when it is first imported; ``ratebound arena render`` sets ``MUJOCO_GL=osmesa``
itself when the variable is unset, since it imports MuJoCo only afterwards.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from empirics.atomic import replacing

#: control steps at which the filmstrip's frames are taken
FRAMES = (0, 15, 40)


def _gl_default() -> None:
    if "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "osmesa"
        os.environ.setdefault("PYOPENGL_PLATFORM", "osmesa")


def frames(name: str, *, steps=FRAMES, width: int = 480, height: int = 360, seed: int = 0):
    """RGB frames (``uint8[h, w, 3]``) of one informed episode of arena ``name``."""
    _gl_default()
    import jax
    import mujoco

    from empirics import arenas, scripted

    env = arenas.load(name)
    init, act = scripted.informed_policy(env)
    state = env.reset(jax.random.key(seed))
    memory = init(jax.random.key(seed + 1))
    symbol = scripted.engineered_symbol(env, state.obs[env.sender])

    @jax.jit
    def tick(state, memory):
        actions, memory = act(state.obs, symbol, memory)
        return env.step(state, actions), memory

    out = []
    with mujoco.Renderer(env.mj_model, height=height, width=width) as renderer:
        data = mujoco.MjData(env.mj_model)
        for t in range(max(steps) + 1):
            if t in steps:
                data.qpos[:] = np.asarray(state.pipeline_state.qpos)
                data.mocap_pos[:] = np.asarray(state.pipeline_state.mocap_pos)
                mujoco.mj_forward(env.mj_model, data)
                renderer.update_scene(data, camera="overview")
                out.append(renderer.render().copy())
            if t < max(steps):
                nxt, memory = tick(state, memory)
                if bool(nxt.done):  # keep the finished episode's last frame
                    continue
                state = nxt
    return out


def render_all(out_dir: str | Path, names=None) -> list[Path]:
    """Write ``<name>.png`` (first frame) and ``<name>_strip.png`` (filmstrip) per arena."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image as mpimg

    from empirics import arenas

    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name in names or arenas.names():
        imgs = frames(name)
        gap = np.full((imgs[0].shape[0], 6, 3), 255, np.uint8)
        strip = np.concatenate(sum(([im, gap] for im in imgs), [])[:-1], axis=1)
        for path, img in (
            (out_dir / f"{name}.png", imgs[0]),
            (out_dir / f"{name}_strip.png", strip),
        ):
            with replacing(path, "wb") as fh:
                mpimg.imsave(fh, img, format="png")
            written.append(path)
    return written
