"""A Fig. 13-style filmstrip: one trial re-posed from its recorded ``sim_qpos`` and rendered
offscreen by MuJoCo (``MUJOCO_GL=egl`` unless the environment says otherwise), frames from one
fixed side camera so the robot moves across the strip as in the paper's photographs."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from hexleap.files import save_figure

os.environ.setdefault("MUJOCO_GL", "egl")

FRAME_W, FRAME_H = 480, 220  # pixels per frame: wide, as the robot's path is
FRAMES = 6
COLUMNS = 3
CAMERA_ELEVATION_DEG = -5.0
CAMERA_HEIGHT = 0.08  # m, where the camera looks at
VIEW_MARGIN_M = 0.9  # m seen beyond the COM span: the robot (0.5 m body, legs ahead and behind)
MIN_VIEW_DISTANCE = 0.45  # m


def render_frames(model, qpos: np.ndarray, com_x: np.ndarray) -> list[np.ndarray]:
    """Render each row of ``qpos`` from a fixed camera that sees the whole ``com_x`` span."""
    import mujoco

    data = mujoco.MjData(model)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    span = float(np.ptp(com_x))
    cam.lookat[:] = [float(np.mean([com_x.min(), com_x.max()])), 0.0, CAMERA_HEIGHT]
    # near enough that the robot fills the frame, far enough that the whole span is in it
    half_fovy = np.radians(model.vis.global_.fovy) / 2
    width_per_distance = 2 * np.tan(half_fovy) * FRAME_W / FRAME_H
    cam.distance = max(MIN_VIEW_DISTANCE, (span + VIEW_MARGIN_M) / width_per_distance)
    cam.azimuth, cam.elevation = 90.0, CAMERA_ELEVATION_DEG  # from -y: +x is to the right
    option = mujoco.MjvOption()
    option.flags[mujoco.mjtVisFlag.mjVIS_RANGEFINDER] = False  # the IR ray is not on a photo
    frames = []
    with mujoco.Renderer(model, FRAME_H, FRAME_W) as renderer:
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_forward(model, data)
            renderer.update_scene(data, cam, scene_option=option)
            frames.append(renderer.render().copy())
    return frames


def write_filmstrip(model, t: np.ndarray, qpos: np.ndarray, com_x: np.ndarray, t0: float,
                    t1: float, path: Path, title: str) -> Path:
    """``FRAMES`` frames evenly over [t0, t1], in reading order with their times, as a PNG."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if qpos.shape[1] != model.nq:
        raise ValueError(f"recorded qpos has {qpos.shape[1]} coordinates, the scene {model.nq}")
    idx = np.unique(np.searchsorted(t, np.linspace(t0, t1, FRAMES)).clip(0, len(t) - 1))
    frames = render_frames(model, qpos[idx], com_x[idx])
    cols = min(COLUMNS, len(frames))
    rows = -(-len(frames) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.4 * cols, 1.75 * rows + 0.4),
                             squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for k, (ax, img, i) in enumerate(zip(axes.flat, frames, idx)):
        ax.imshow(img)
        ax.set_title(f"{k + 1}: t = {t[i]:.2f} s", fontsize=9)
    fig.suptitle(title, fontsize=10)
    fig.tight_layout()
    return save_figure(fig, path, dpi=130)
