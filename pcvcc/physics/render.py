"""A run on a MuJoCo plant, drawn by MuJoCo's offscreen renderer as an animated GIF.

MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first imported, and a backend that is
missing can fail hard, so the frames are drawn in a child process (`python -m
pcvcc.physics.render`), tried with MUJOCO_GL=egl, then osmesa (Debian: libegl1 with Mesa's
libegl-mesa0, or libosmesa6). Where neither works, render_animation says so in one line and the
run's other figures are unaffected.

The frames are the log's true configurations (x_sp, y_sp, mu, wheels, joints) put back into the
model level on the floor (the chassis' sink and tilt, about 1e-6 m and rad, are not logged and
cannot be seen at this scale), with the desired path drawn as dots and the hands' path so far.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

BACKENDS = ("egl", "osmesa")
FPS = 12
SIZE = (360, 480)   # height, width [px]


def render_animation(config_source: str, plant: str, log_path: Path, out: Path, *, fps: int = FPS) -> tuple[bool, str]:
    """Draw the run in `log_path` into `out` (a GIF).

    Returns:
        (done, message): whether the GIF was written, and one line saying which renderer drew
        it or why none could.
    """
    errors = []
    for gl in BACKENDS:
        env = dict(os.environ, MUJOCO_GL=gl)
        env.pop("PYOPENGL_PLATFORM", None)
        cmd = [sys.executable, "-m", "pcvcc.physics.render", "--config", config_source, "--plant", plant,
               "--log", str(log_path), "--out", str(out), "--fps", str(fps)]
        done = subprocess.run(cmd, env=env, capture_output=True, text=True)
        if done.returncode == 0:
            return True, f"animation drawn offscreen (MUJOCO_GL={gl}): {out}"
        last = (done.stderr.strip().splitlines() or ["no output"])[-1]
        errors.append(f"{gl}: {last[:160]}")
    return False, ("no offscreen renderer for the animation (" + "; ".join(errors) + "); install the Debian "
                   "packages libegl1 libegl-mesa0 (or libosmesa6); the figures are written")


def _frames(config_source: str, plant: str, log_path: Path, fps: int):
    import mujoco

    from pcvcc.config import load_config
    from pcvcc.physics.mujoco_world import scene_for
    from pcvcc.tasks.log import RunLog

    config = load_config(config_source)
    spec = config.plant(plant)
    log = RunLog.read(log_path, config.m)
    scene = scene_for(config, spec)
    model, data = scene.model, mujoco.MjData(scene.model)
    t, q_all = log.col("t"), log.data[:, 1:1 + config.nq]
    r, r_p = log.block("r"), log.block("r_p")
    # one frame every 1/fps s of the run (a long run's log is sparser after its first minute)
    frames = np.unique(np.searchsorted(t, np.arange(t[0], t[-1] + 0.5 / fps, 1.0 / fps)).clip(0, len(t) - 1))
    renderer = mujoco.Renderer(model, *SIZE)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.distance, cam.azimuth, cam.elevation = 2.8, 140.0, -24.0
    path_dots = r_p[:: max(1, len(r_p) // 120)]
    for k in frames:
        scene.place(data, q_all[k])
        cam.lookat[:] = (q_all[k, 0] + 0.6 * np.cos(q_all[k, 2]), q_all[k, 1] + 0.6 * np.sin(q_all[k, 2]), 0.35)
        renderer.update_scene(data, camera=cam)
        scn = renderer.scene
        trail = r[frames[frames <= k]]
        for points, rgba, size in ((path_dots[:, :3], (0, 0, 0, 1), 0.006), (path_dots[:, 3:], (0, 0, 0, 1), 0.006),
                                   (trail[:, :3], (0.1, 0.4, 1, 1), 0.004), (trail[:, 3:], (0.9, 0.2, 0.1, 1), 0.004)):
            for p in points:
                if scn.ngeom >= scn.maxgeom:
                    break
                mujoco.mjv_initGeom(scn.geoms[scn.ngeom], mujoco.mjtGeom.mjGEOM_SPHERE, np.array([size, 0, 0]),
                                    np.asarray(p, dtype=float), np.eye(3).ravel(), np.array(rgba, dtype=np.float32))
                scn.ngeom += 1
        yield renderer.render().copy()
    renderer.close()


def _main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="draw a MuJoCo run's log as an animated GIF (see pcvcc.physics.render)")
    ap.add_argument("--config", required=True)
    ap.add_argument("--plant", required=True)
    ap.add_argument("--log", type=Path, required=True)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--fps", type=int, default=FPS)
    args = ap.parse_args(argv)
    from PIL import Image

    from pcvcc.files import atomic_path

    images = [Image.fromarray(frame) for frame in _frames(args.config, args.plant, args.log, args.fps)]
    palette = [im.convert("P", palette=Image.Palette.ADAPTIVE, colors=128) for im in images]
    with atomic_path(args.out) as tmp:
        palette[0].save(tmp, format="GIF", save_all=True, append_images=palette[1:], duration=int(1000 / args.fps),
                        loop=0, optimize=True)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
