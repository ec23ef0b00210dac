"""Rerun recordings of a lab trial, written headlessly to an ``.rrd`` file (open: ``rerun F``).

What a recording holds (entity paths):

* ``world/robot/<body>``: each body's world pose per frame (Transform3D, ``--fps`` frames a
  second); its geoms once, static, beneath it (``.../<geom>``: the leg rims' meshes, the shell's
  box, hubs and links);
* ``world/scenery/<geom>``: every static geom that is not the floor (an obstacle); the floor as
  a thin slab; ``world/force_plate``: the plate's outline;
* ``world/markers/leds``: the measured LEDs (Points3D; lost ones left out);
  ``world/markers/com``: the COM rebuilt from them;
* ``world/grf``: the plate's ground reaction force as an arrow from the centre of pressure
  (``GRF_M_PER_N`` metres per newton);
* ``world/com_path/sim`` and ``world/com_path/model``: the simulated COM path and the three-leg
  model's predicted one (if the trial has ``model_*`` arrays), as line strips;
* ``phase``: the controller's phase changes (TextLog), if the trial recorded ``sim_phase``;
* ``plots/<quantity>/<source>``: time series (Scalars) of forward and vertical velocity, pitch,
  pitch rate, COM height and the plate's forces, from ``sim``, ``markers`` and ``model``.

Time is the ``sim_time`` timeline (a duration, seconds). Long series go in with
``rr.send_columns``, one call an entity.
"""

from __future__ import annotations

import math
from pathlib import Path

import mujoco
import numpy as np
import rerun as rr

from hexleap.config_tables import check_number
from hexleap.errors import HexleapError
from hexleap.files import check_output_file
from hexleap.lab import kinds
from hexleap.lab.instrumented import Instruments, run_instrumented
from hexleap.lab.trial import TrialOutcome
from hexleap.robot import constants as C
from hexleap.robot.builder import compile_scene

TIMELINE = "sim_time"
FPS = 100.0
"""3-D frames a second of simulated time (the scalars keep every sample)."""
GRF_M_PER_N = 0.002
"""Arrow length per newton of ground reaction force [m/N]: the robot's weight is 12 cm."""
FLOOR_EXTENT_M = (4.0, 1.0)
"""Size of the slab drawn for the floor plane [m]."""

_ROBOT_RGBA = {"leg": (40, 40, 40, 255), "shell": (190, 140, 50, 255),
               "other": (150, 150, 150, 255)}
_OBSTACLE_RGBA = (200, 60, 60, 255)


def _xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are w-first, rerun's are x-first."""
    q = np.asarray(q_wxyz, float)
    return q[..., [1, 2, 3, 0]]


def _geom_archetype(m: mujoco.MjModel, g: int, rgba):
    """A rerun archetype drawing geom ``g`` in its own frame, or None (planes, unknown types)."""
    T = mujoco.mjtGeom
    t, size = m.geom_type[g], m.geom_size[g]
    if t == T.mjGEOM_MESH:
        k = m.geom_dataid[g]
        va, vn = m.mesh_vertadr[k], m.mesh_vertnum[k]
        fa, fn = m.mesh_faceadr[k], m.mesh_facenum[k]
        return rr.Mesh3D(vertex_positions=m.mesh_vert[va:va + vn],
                         triangle_indices=m.mesh_face[fa:fa + fn], albedo_factor=rgba)
    if t == T.mjGEOM_BOX:
        return rr.Boxes3D(half_sizes=[size], colors=[rgba], fill_mode="solid")
    if t == T.mjGEOM_CYLINDER:
        return rr.Cylinders3D(lengths=[2 * size[1]], radii=[size[0]], colors=[rgba],
                              fill_mode="solid")
    if t == T.mjGEOM_CAPSULE:
        return rr.Capsules3D(lengths=[2 * size[1]], radii=[size[0]],
                             translations=[[0, 0, -size[1]]], colors=[rgba])
    if t == T.mjGEOM_SPHERE:
        return rr.Ellipsoids3D(half_sizes=[[size[0]] * 3], colors=[rgba], fill_mode="solid")
    return None


def _log_static_geom(rec: rr.RecordingStream, path: str, m: mujoco.MjModel, g: int, rgba,
                     pos=None, quat=None) -> None:
    arch = _geom_archetype(m, g, rgba)
    if arch is None:
        return
    pos = m.geom_pos[g] if pos is None else pos
    quat = m.geom_quat[g] if quat is None else quat
    rec.log(path, rr.Transform3D(translation=pos, quaternion=_xyzw(quat)), static=True)
    rec.log(path, arch, static=True)


def _name(m: mujoco.MjModel, obj, i: int, kind: str) -> str:
    return mujoco.mj_id2name(m, obj, i) or f"{kind}{i}"


def _robot(rec: rr.RecordingStream, m: mujoco.MjModel, a: dict, fps: float) -> None:
    """Static geoms once; per-body world transforms at ``fps`` from ``sim_qpos`` (or only the
    chassis, from ``sim_body_pos``/``sim_body_quat``, if the trial kept no full state)."""
    t = a["sim_time_s"]
    if len(t) == 0:
        return
    step = max(1, int(round(1.0 / (fps * np.median(np.diff(t)))))) if len(t) > 1 else 1
    idx = np.arange(0, len(t), step)
    times = rr.TimeColumn(TIMELINE, duration=t[idx])
    chassis = m.body(C.CHASSIS).id
    bodies = [b for b in range(1, m.nbody)] if "sim_qpos" in a else [chassis]
    for g in range(m.ngeom):
        b = m.geom_bodyid[g]
        if b not in bodies:
            continue
        kind = ("shell" if g == m.geom(C.CHASSIS_GEOM).id else
                "leg" if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH else "other")
        _log_static_geom(rec, f"world/robot/{_name(m, mujoco.mjtObj.mjOBJ_BODY, b, 'body')}/"
                         f"{_name(m, mujoco.mjtObj.mjOBJ_GEOM, g, 'geom')}", m, g,
                         _ROBOT_RGBA[kind])
    if "sim_qpos" in a:
        d = mujoco.MjData(m)
        xpos = np.zeros((len(idx), m.nbody, 3))
        xquat = np.zeros((len(idx), m.nbody, 4))
        for j, i in enumerate(idx):
            d.qpos[:] = a["sim_qpos"][i]
            mujoco.mj_kinematics(m, d)
            xpos[j], xquat[j] = d.xpos, d.xquat
    else:
        xpos = np.zeros((len(idx), m.nbody, 3))
        xquat = np.zeros((len(idx), m.nbody, 4))
        xpos[:, chassis], xquat[:, chassis] = a["sim_body_pos"][idx], a["sim_body_quat"][idx]
    for b in bodies:
        rec.send_columns(f"world/robot/{_name(m, mujoco.mjtObj.mjOBJ_BODY, b, 'body')}",
                         indexes=[times],
                         columns=rr.Transform3D.columns(translation=xpos[:, b],
                                                        quaternion=_xyzw(xquat[:, b])))


def _scenery(rec: rr.RecordingStream, m: mujoco.MjModel, row: dict) -> None:
    d = mujoco.MjData(m)
    mujoco.mj_kinematics(m, d)
    floor = m.geom(C.FLOOR).id
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != 0 or g == floor:
            continue
        _log_static_geom(rec, f"world/scenery/{_name(m, mujoco.mjtObj.mjOBJ_GEOM, g, 'geom')}",
                         m, g, _OBSTACLE_RGBA, pos=d.geom_xpos[g],
                         quat=_mat_quat(d.geom_xmat[g]))
    lx, ly = FLOOR_EXTENT_M
    rec.log("world/scenery/floor", rr.Boxes3D(centers=[[lx / 2 - 0.5, 0, -0.0025]],
                                              half_sizes=[[lx / 2, ly / 2, 0.0025]],
                                              colors=[(60, 80, 100, 255)], fill_mode="solid"),
            static=True)
    if "plate_size_x" in row:
        cx, cy, hx, hy = (row["plate_center_x"], row["plate_center_y"],
                          row["plate_size_x"] / 2, row["plate_size_y"] / 2)
        z = 0.001
        rec.log("world/force_plate", rr.LineStrips3D(
            [[[cx - hx, cy - hy, z], [cx + hx, cy - hy, z], [cx + hx, cy + hy, z],
              [cx - hx, cy + hy, z], [cx - hx, cy - hy, z]]], colors=[(230, 230, 60, 255)],
            radii=[0.003]), static=True)


def _mat_quat(xmat: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.asarray(xmat, float).ravel())
    return q


def _points_columns(frames: np.ndarray):
    """Points3D columns of (n, k, 3) frames, NaN points dropped (variable lengths)."""
    ok = ~np.isnan(frames).any(axis=2)
    return rr.Points3D.columns(positions=frames[ok]).partition(ok.sum(axis=1)), ok


def _markers(rec: rr.RecordingStream, a: dict) -> None:
    if "markers_pos" not in a or not len(a["markers_time_s"]):
        return
    times = rr.TimeColumn(TIMELINE, duration=a["markers_time_s"])
    cols, _ = _points_columns(a["markers_pos"])
    rec.log("world/markers/leds", rr.Points3D.from_fields(radii=[0.008],
                                                        colors=[(255, 30, 30, 255)]),
            static=True)
    rec.send_columns("world/markers/leds", indexes=[times], columns=cols)
    cols, _ = _points_columns(a["markers_com"][:, None, :])
    rec.log("world/markers/com", rr.Points3D.from_fields(radii=[0.01],
                                                       colors=[(30, 200, 255, 255)]),
            static=True)
    rec.send_columns("world/markers/com", indexes=[times], columns=cols)


def _grf(rec: rr.RecordingStream, a: dict) -> None:
    if "plate_force" not in a or not len(a["plate_time_s"]):
        return
    t, f, cop = a["plate_time_s"], a["plate_force"], a["plate_cop"]
    loaded = np.isfinite(cop).all(axis=1)
    origins = np.c_[np.where(loaded[:, None], cop, 0.0), np.zeros(len(t))]
    rec.log("world/grf", rr.Arrows3D.from_fields(colors=[(60, 220, 60, 255)], radii=[0.004]),
            static=True)
    rec.send_columns("world/grf", indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                     columns=rr.Arrows3D.columns(vectors=(f * GRF_M_PER_N)[loaded],
                                                 origins=origins[loaded]).partition(
                         loaded.astype(int)))


def _paths(rec: rr.RecordingStream, a: dict) -> None:
    com = a["sim_com"]
    if len(com) > 1:
        rec.log("world/com_path/sim", rr.LineStrips3D([com], colors=[(255, 255, 255, 255)],
                                                      radii=[0.002]), static=True)
    if "model_x" in a and len(a["model_x"]) > 1:
        y = float(np.nanmean(com[:, 1])) if len(com) else 0.0
        path = np.c_[a["model_x"], np.full(len(a["model_x"]), y), a["model_z"]]
        # one strip per predicted piece (a leap's steps are separated by NaN rows)
        ok = np.isfinite(path).all(axis=1)
        edges = np.flatnonzero(np.diff(np.r_[0, ok.astype(int), 0]))
        strips = [path[i:j] for i, j in zip(edges[::2], edges[1::2]) if j - i > 1]
        if strips:
            rec.log("world/com_path/model", rr.LineStrips3D(strips, colors=[(255, 120, 0, 255)],
                                                            radii=[0.003]), static=True)


def _phase(rec: rr.RecordingStream, a: dict) -> None:
    if "sim_phase" not in a or not len(a["sim_phase"]):
        return
    ph, t = a["sim_phase"], a["sim_time_s"]
    change = np.r_[True, ph[1:] != ph[:-1]]
    rec.send_columns("phase", indexes=[rr.TimeColumn(TIMELINE, duration=t[change])],
                     columns=rr.TextLog.columns(text=[str(p) for p in ph[change]]))


def _series(rec: rr.RecordingStream, path: str, t: np.ndarray, v: np.ndarray) -> None:
    ok = np.isfinite(v)
    if ok.any():
        rec.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t[ok])],
                         columns=rr.Scalars.columns(scalars=v[ok]))


def _plots(rec: rr.RecordingStream, a: dict) -> None:
    t = a["sim_time_s"]
    _series(rec, "plots/vx/sim", t, a["sim_vx"])
    _series(rec, "plots/vz/sim", t, a["sim_vz"])
    _series(rec, "plots/pitch_deg/sim", t, np.degrees(a["sim_pitch"]))
    _series(rec, "plots/pitch_rate_deg_s/sim", t, np.degrees(a["sim_pitch_rate"]))
    _series(rec, "plots/height/sim", t, a["sim_com"][:, 2])
    if "markers_com" in a and len(a["markers_time_s"]):
        tm = a["markers_time_s"]
        _series(rec, "plots/pitch_deg/markers", tm, np.degrees(a["markers_pitch"]))
        _series(rec, "plots/height/markers", tm, a["markers_com"][:, 2])
        if "markers_vx" in a:
            _series(rec, "plots/vx/markers", tm, a["markers_vx"])
            _series(rec, "plots/vz/markers", tm, a["markers_vz"])
            _series(rec, "plots/pitch_rate_deg_s/markers", tm,
                    np.degrees(a["markers_pitch_rate"]))
    if "model_time_s" in a:
        tm = a["model_time_s"]
        for key, path, scale in (("model_vx", "vx", 1.0), ("model_vz", "vz", 1.0),
                                 ("model_pitch", "pitch_deg", 180 / math.pi),
                                 ("model_pitch_rate", "pitch_rate_deg_s", 180 / math.pi),
                                 ("model_z", "height", 1.0)):
            if key in a:
                _series(rec, f"plots/{path}/model", tm, np.asarray(a[key]) * scale)
    if "plate_force" in a and len(a["plate_time_s"]):
        for k, axis in enumerate("xyz"):
            _series(rec, f"plots/grf/{axis}", a["plate_time_s"], a["plate_force"][:, k])


def check_recording_path(path: str | Path) -> Path:
    """``path`` as a Path if a recording can be written there, else a one-line error (the
    package's one output check, :func:`hexleap.files.check_output_file`)."""
    path = Path(path)
    if path.suffix != ".rrd":
        raise HexleapError(f"recording file {str(path)!r} must end in .rrd")
    return check_output_file(path, "recording file")


def write_recording(path: str | Path, model: mujoco.MjModel, outcome: TrialOutcome,
                    fps: float = FPS, application_id: str = "hexleap") -> Path:
    """Write ``outcome`` (a trial of ``model``'s scene) to the rerun file ``path``."""
    path = check_recording_path(path)
    check_number("recording fps", fps, lo=0.0, lo_open=True, unit="frames/s")
    rec = rr.RecordingStream(application_id)
    try:
        rec.save(path)  # headless: everything logged goes to the file, no viewer
    except RuntimeError as exc:  # rerun's own error for a file it cannot create
        raise HexleapError(f"recording file {path} cannot be written ({exc})") from None
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    a = outcome.arrays
    _scenery(rec, model, outcome.row)
    _robot(rec, model, a, fps)
    _markers(rec, a)
    _grf(rec, a)
    _paths(rec, a)
    _phase(rec, a)
    _plots(rec, a)
    if outcome.failed:
        t_end = float(a["sim_time_s"][-1]) if len(a["sim_time_s"]) else 0.0
        rec.set_time(TIMELINE, duration=t_end)
        rec.log("phase", rr.TextLog(f"FAILED: {outcome.row['reason']}", level="ERROR"))
    rec.flush()
    rec.disconnect()
    return path


def record_trial(config, path: str | Path, seed: int | None = None,
                 duration: float | None = None, controller=None, instruments=None,
                 model: mujoco.MjModel | None = None, fps: float = FPS) -> TrialOutcome:
    """Run one instrumented trial keeping its full state, write its recording, return it.

    One run serves both the recording and a printout: the outcome's ``result`` is the
    :class:`~hexleap.sim.simulation.RunResult` that ``run_trial(config, duration)`` gives
    (the same physics, bit for bit, and the same ``measure()``; a divergence is a failed
    result, never an exception). An outcome already run (``run_instrumented(...,
    instruments=Instruments(full_state=True))``) is recorded by :func:`write_recording`."""
    from dataclasses import replace


    if model is None:
        model = compile_scene(config.params, config.model)
    instruments = replace(instruments or Instruments(), full_state=True)
    outcome = run_instrumented(config, seed=seed, instruments=instruments, duration=duration,
                               controller=controller, model=model)
    write_recording(path, model, outcome, fps=fps)
    return outcome


def record_stored_trial(spec, outcome: TrialOutcome, path: Path) -> Path | None:
    """Write the rerun recording of a finished batch trial from its stored ``outcome`` (the
    batch keeps the full state, ``sim_qpos``: nothing is run again); None for a kind without
    physics (no scene to record)."""

    kind = kinds.TRIAL_KINDS[spec.kind]
    if kind.build_model is None or "sim_qpos" not in outcome.arrays:
        return None
    write_recording(path, kind.build_model(spec), outcome)
    return path
