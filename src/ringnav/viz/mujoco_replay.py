"""Replay a recorded run in MuJoCo's renderer, seen from above, as a GIF.

Needs the optional extra ``ringnav[physics]`` (the ``mujoco`` package) and a
headless OpenGL context: ``MUJOCO_GL=egl`` (set here on Linux when the variable
is unset and mujoco is not yet imported) or ``osmesa``. Without the package,
:class:`~ringnav.core.errors.MissingExtraError` says so in one line; where no context
can be made, :class:`RendererUnavailable` does. Nothing is written in either case.

This is a *replay*: the scene is generated from the run's ring and the paper
robot's dimensions (chassis 0.23 x 0.12 x 0.15 m, wheels of radius 0.066 m on a
0.20 m track, a caster), and the robot and reference are mocap bodies placed at
the recorded poses, so it works the same for a kinematic run and a physics run
and depends on no particular physics model.
"""

from __future__ import annotations

import itertools
import math
import os
import sys
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from ringnav.core.errors import ConfigError, require_extra
from ringnav.references.ring import Ring
from ringnav.viz.frames import (
    TRAIL_POINTS,
    AnimationOptions,
    AnimationSummary,
    body_scale,
    float_signals,
    frame_indices,
    save_gif,
    to_palette,
    trail_samples,
    trail_window,
    view_limits,
)

#: The paper robot (NOTES.md): chassis height, wheel radius and track, m.
CHASSIS_HEIGHT = 0.15
WHEEL_RADIUS = 0.066
WHEEL_TRACK = 0.20
RING_SEGMENTS = 120
#: Vertical field of view of the camera, degrees (the view is fitted to the run's square).
FOVY_DEG = 30.0


class RendererUnavailable(ConfigError):
    """No headless OpenGL context for MuJoCo's renderer can be created."""


def _mujoco() -> Any:
    if sys.platform.startswith("linux"):  # read by mujoco when first imported
        os.environ.setdefault("MUJOCO_GL", "egl")
    return require_extra("mujoco", "physics", field="renderer", feature="MuJoCo's renderer")


def replay_xml(
    *,
    limits: tuple[float, float, float, float],
    scale: float,
    options: AnimationOptions,
) -> str:
    """MJCF of the replay scene: a floor, and the robot and the reference as mocap bodies.

    The floor covers the square ``limits`` ``(x0, x1, y0, y1)``; the robot is drawn
    ``scale`` times its size. :func:`top_camera` looks at it from above. The ring
    and the trails are drawn as lines added to each frame's scene (primitive geoms
    along the ring would cost ten times the rendering time in software GL).
    """
    x0, x1, y0, y1 = limits
    cx, cy, half = 0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x1 - x0)
    px = round(options.size * options.dpi)
    L, W, H = (scale * d for d in (options.body_length, options.body_width, CHASSIS_HEIGHT))
    r, track = scale * WHEEL_RADIUS, scale * WHEEL_TRACK
    return f"""<mujoco model="ringnav_replay">
  <visual>
    <global offwidth="{px}" offheight="{px}" fovy="{FOVY_DEG:g}"/>
    <quality shadowsize="0" offsamples="0"/>
    <headlight ambient="0.5 0.5 0.5" diffuse="0.5 0.5 0.5"/>
  </visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" width="64" height="64"
             rgb1="0.93 0.93 0.93" rgb2="0.86 0.86 0.86"/>
    <material name="floor" texture="grid" texrepeat="1 1" texuniform="true"/>
  </asset>
  <default><geom contype="0" conaffinity="0"/></default>
  <worldbody>
    <light pos="{cx:.6g} {cy:.6g} 10" dir="0 0 -1" castshadow="false"/>
    <geom type="plane" material="floor" pos="{cx:.6g} {cy:.6g} 0" size="{2 * half:.6g} \
{2 * half:.6g} 0.1"/>
    <body name="robot" mocap="true">
      <geom type="box" size="{L / 2:.5g} {W / 2:.5g} {H / 2:.5g}" pos="0 0 {r:.5g}"
            rgba="1 0.5 0.05 1"/>
      <geom type="box" size="{L / 8:.5g} {W / 4:.5g} {H / 20:.5g}" pos="{3 * L / 8:.5g} 0 \
{r + H / 2:.5g}" rgba="0.2 0.2 0.2 1"/>
      <geom type="cylinder" size="{r:.5g} {0.1 * r:.5g}" pos="0 {track / 2:.5g} {r:.5g}"
            euler="90 0 0" rgba="0.1 0.1 0.1 1"/>
      <geom type="cylinder" size="{r:.5g} {0.1 * r:.5g}" pos="0 {-track / 2:.5g} {r:.5g}"
            euler="90 0 0" rgba="0.1 0.1 0.1 1"/>
      <geom type="sphere" size="{0.3 * r:.5g}" pos="{-0.4 * L:.5g} 0 {0.3 * r:.5g}"
            rgba="0.4 0.4 0.4 1"/>
    </body>
    <body name="reference" mocap="true">
      <geom type="sphere" size="{0.15 * L:.5g}" pos="0 0 {H + r:.5g}" rgba="0.84 0.15 0.16 1"/>
    </body>
  </worldbody>
</mujoco>
"""


def top_camera(mujoco: Any, limits: tuple[float, float, float, float]) -> Any:
    """A free camera straight above the centre of ``limits``, framing the square (+x right)."""
    x0, x1, y0, y1 = limits
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = (0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.0)
    cam.distance = 0.5 * (x1 - x0) / math.tan(math.radians(FOVY_DEG) / 2)
    cam.elevation = -90.0
    cam.azimuth = 90.0
    return cam


def _add_trail(mujoco: Any, scene: Any, xy: np.ndarray, rgba: np.ndarray, z: float) -> None:
    """Append line segments through the points ``xy`` (n, 2) to a rendered scene."""
    for a, b in itertools.pairwise(xy):
        if scene.ngeom >= scene.maxgeom:
            return
        g = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            g, mujoco.mjtGeom.mjGEOM_LINE, np.zeros(3), np.zeros(3), np.eye(3).ravel(), rgba
        )
        mujoco.mjv_connector(
            g, mujoco.mjtGeom.mjGEOM_LINE, 2.0, np.array([a[0], a[1], z]), np.array([b[0], b[1], z])
        )
        scene.ngeom += 1


def animate_mujoco(
    signals: Mapping[str, Any],
    path: Path,
    *,
    ring: Ring | None = None,
    title: str = "",
    options: AnimationOptions | None = None,
) -> AnimationSummary:
    """Write a GIF of one run rendered by MuJoCo (same frames as :func:`~.animate.animate`).

    Raises
    ------
    MissingExtraError
        ``mujoco`` is not installed.
    RendererUnavailable
        No headless OpenGL context can be created.
    """
    from PIL import Image, ImageDraw, ImageFont

    opts = options or AnimationOptions()
    sig = float_signals(signals)
    if not all(n in sig for n in ("t", "x", "y", "theta")):
        raise ConfigError("animation", "MuJoCo's replay needs the robot's t, x, y, theta")
    t = sig["t"]
    frames = frame_indices(t, opts)
    fine = trail_samples(t, TRAIL_POINTS // 10)
    limits = view_limits(sig, ring)
    scale = body_scale(limits[1] - limits[0], opts)
    mujoco = _mujoco()
    model = mujoco.MjModel.from_xml_string(replay_xml(limits=limits, scale=scale, options=opts))
    data = mujoco.MjData(model)
    px = round(opts.size * opts.dpi)
    font = ImageFont.load_default(size=max(11, px // 36))  # 18 px text on the 640 px GIF
    renderer = _renderer(mujoco, model, px)
    camera = top_camera(mujoco, limits)
    ring_xy = None
    if ring is not None:
        a = np.linspace(0.0, 2.0 * np.pi, RING_SEGMENTS + 1)
        ring_xy = np.column_stack((ring.cx + ring.rho * np.cos(a), ring.cy + ring.rho * np.sin(a)))
    images = []
    try:
        for k in frames.tolist():
            _place_bodies(data, sig, k)
            mujoco.mj_kinematics(model, data)
            renderer.update_scene(data, camera=camera)
            if ring_xy is not None:
                _add_trail(mujoco, renderer.scene, ring_xy, _RING_RGBA, 0.001)
            _add_trails(mujoco, renderer.scene, sig, trail_window(t, fine, k, opts.trail))
            image = Image.fromarray(renderer.render())
            draw = ImageDraw.Draw(image)
            draw.text((8, 6), f"{title}  t = {t[k]:5.2f} s".strip(), fill=(0, 0, 0), font=font)
            images.append(to_palette(np.asarray(image)))
    finally:
        renderer.close()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    save_gif(images, path, opts.fps)
    return AnimationSummary(path=path, frames=len(images), fps=opts.fps, body_scale=float(scale))


_ROBOT_RGBA = np.array([0.0, 0.0, 0.0, 1.0], dtype=np.float32)
_REF_RGBA = np.array([0.84, 0.15, 0.16, 0.6], dtype=np.float32)
_RING_RGBA = np.array([0.12, 0.47, 0.71, 1.0], dtype=np.float32)


def _renderer(mujoco: Any, model: Any, px: int) -> Any:
    """MuJoCo's offscreen renderer of ``px`` x ``px`` pixels, or :class:`RendererUnavailable`."""
    try:
        return mujoco.Renderer(model, px, px)
    except Exception as exc:  # no GL context: mujoco raises several kinds
        detail = " ".join(str(exc).split())
        raise RendererUnavailable(
            "renderer",
            f"MuJoCo's renderer found no headless OpenGL context (MUJOCO_GL="
            f"{os.environ.get('MUJOCO_GL', '')}; try egl or osmesa): {detail}",
        ) from None


def _has_reference(sig: Mapping[str, np.ndarray]) -> bool:
    return all(n in sig for n in ("x_r", "y_r", "theta_r"))


def _place_bodies(data: Any, sig: Mapping[str, np.ndarray], k: int) -> None:
    """The mocap robot at the pose of sample ``k``, the reference at its point (or hidden)."""
    th = sig["theta"][k]
    data.mocap_pos[0] = (sig["x"][k], sig["y"][k], 0.0)
    data.mocap_quat[0] = (math.cos(th / 2), 0.0, 0.0, math.sin(th / 2))
    if _has_reference(sig):
        data.mocap_pos[1] = (sig["x_r"][k], sig["y_r"][k], 0.0)
    else:
        data.mocap_pos[1] = (0.0, 0.0, -10.0)  # below the floor: hidden


def _add_trails(mujoco: Any, scene: Any, sig: Mapping[str, np.ndarray], past: np.ndarray) -> None:
    """The reference's trail (when recorded) and the robot's through the samples ``past``."""
    if _has_reference(sig):
        xy_r = np.column_stack((sig["x_r"][past], sig["y_r"][past]))
        _add_trail(mujoco, scene, xy_r, _REF_RGBA, 0.002)
    _add_trail(mujoco, scene, np.column_stack((sig["x"][past], sig["y"][past])), _ROBOT_RGBA, 0.003)
