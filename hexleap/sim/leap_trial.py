"""The autonomous leap trial: run toward the obstacle, regulate, leap, land, run on.

An experiment TOML with a ``[leap]`` table (``experiments/hurdle.toml``, ``ditch.toml``;
:mod:`hexleap.sim.leap_config`) runs this instead of plain running. The robot starts at rest
with its front ``start_distance`` m before the obstacle's near face;
:class:`~hexleap.control.leap_controller.LeapController` does the rest from the rangefinder
(hurdle), by the downward rangefinder's sighting of the ditch's edge or by time (ditch). Every control tick records the body state and which robot geoms
touch the ground or the obstacle (a :class:`~hexleap.sim.leap_analysis.TickRecord`);
:func:`~hexleap.sim.leap_analysis.analyse` turns that into the trial record.
"""

from __future__ import annotations

import copy
import json
import math
import time
from dataclasses import fields
from pathlib import Path

import mujoco
import numpy as np

from hexleap.control.leap_controller import (
    FIRST_STEP,
    EdgeTrigger,
    LeapController,
    RegulationSettings,
)
from hexleap.control.leap_feedback import ImuReading
from hexleap.errors import HexleapError
from hexleap.planning.leap_sequence import LeapSequence
from hexleap.planning.margin_design import design_for_lead
from hexleap.planning.stride_regulator import StrideMap
from hexleap.robot.mounts import DownRangerMount, RangerMount
from hexleap.robot.scenes import (CLEARANCE_CAP_M, GROUND_GEOMS, GROUND_SENSOR, OBSTACLE_GEOMS,
                                  SHELL_GROUND_SENSOR, TOUCH_SENSOR, check_scene,
                                  compile_obstacle_scene, obstacle_position, place_obstacle)
from hexleap.sensors.rangefinder import (EdgeFinder, ObstacleRanger, SharpGP2Y0A41SK0F,
                                         SharpGP2Y0A710)
from hexleap.sim.config import ExperimentConfig
from hexleap.sim.leap_analysis import (
    LeapTrialResult,
    TickRecord,
    analyse,
    regulation_record,
)
from hexleap.sim.leap_config import (LeapSettings, grippy_sequence, leap_sequence,
                                     nominal_speed)
from hexleap.sim.leap_prediction import Approach, predict_from_trigger
from hexleap.sim.simulation import RobotSim, SimulationDiverged

DOWN_SEED_OFFSET = 7919
"""The downward rangefinder's noise seed is the run's seed plus this (its own stream)."""
WATCH_BEFORE_M = 1.5
"""Contacts are watched at every physics step from this far before the obstacle [m] (the
chassis frame; the leap's trigger comes at d_j < 0.5 m, its steps after it)."""


class LeapTrial:
    """One trial, steppable: ``advance()`` runs control ticks, ``snapshot()``/``restore()``
    let an optimiser replay the leap from one approach (same scene, sensor, controller)."""

    def __init__(self, config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
                 sequence: LeapSequence | None = None,
                 model: mujoco.MjModel | None = None,
                 sequence_b: LeapSequence | None = None) -> None:
        """``sequence`` / ``sequence_b``: the leaps led by tripod A / B (default: the
        config's; ``sequence`` given alone serves both, as it did before ``sequence_b``).
        ``model``: a compiled scene to reuse (its obstacle is moved to this trial's start, and
        must be of the config's ``[scene]`` size: a one-line error otherwise); default: the
        scene compiled from ``config.scene``."""
        self.wall0 = time.perf_counter()
        self.config, self.leap, self.base = config, leap, Path(base)
        p = config.params
        self.obstacle_x = obstacle_position(p, leap.start_distance)
        if model is None:
            model = compile_obstacle_scene(leap.scene, p, config.model, self.obstacle_x,
                                           config.scene)
        check_scene(model, leap.scene, config.scene)
        place_obstacle(model, leap.scene, self.obstacle_x)
        # the obstacle's extent along the runway [m] (the configured hurdle's depth, the
        # ditch's width): its far face is obstacle_x plus this
        self.obstacle_depth = config.scene.depth(leap.scene)
        self.sim = sim = RobotSim(config, model)
        self.seq = sequence if sequence is not None else leap_sequence(config, leap, base)
        if sequence_b is None:
            sequence_b = (self.seq if sequence is not None
                          else leap_sequence(config, leap, base, "B"))
        self.seq_b = sequence_b
        g = config.gait
        self.reg = None
        if leap.trigger == "range":
            slope, offset, lo, hi = leap.stride_map
            self.reg = RegulationSettings(leap.d_j, StrideMap(slope, offset, (lo, hi)),
                                          g.slow_angle_deg, g.period / 2, leap.p_inc,
                                          leap.p_dec, d_j_b=leap.d_j_b,
                                          slack_strides=leap.slack_strides,
                                          spread_lead_strides=leap.spread_lead_strides,
                                          replan_min_strides=leap.replan_min_strides,
                                          replan_p_inc=leap.replan_p_inc,
                                          replan_p_dec=leap.replan_p_dec,
                                          near_regulation=leap.near_regulation,
                                          learn_stride_map=leap.learn_stride_map,
                                          learn_stride_scale=leap.learn_stride_scale,
                                          stride_map_prior_strides=(
                                              leap.stride_map_prior_strides),
                                          grippy_accel_std=leap.grippy_accel_std,
                                          grippy_d_j=leap.grippy_d_j,
                                          slippery_accel_std=leap.slippery_accel_std,
                                          slippery_d_j=leap.slippery_d_j,
                                          slippery_window_s=leap.slippery_window_s,
                                          floor_window_s=leap.floor_window_s)
        edge = None
        self.down_sensor = self.edge_finder = None
        if leap.trigger == "ditch_edge":
            slope, offset, _, _ = leap.stride_map
            edge = EdgeTrigger(leap.d_j, nominal_speed(leap, g),
                               slope * g.slow_angle_deg + offset)
            # its own noise stream: the forward part's draws stay those of the seed
            self.down_sensor = SharpGP2Y0A41SK0F(seed=config.run.seed + DOWN_SEED_OFFSET)
            self.edge_finder = EdgeFinder(
                DownRangerMount(tilt_deg=config.model.down_ranger_tilt_deg),
                leap.running_height, p.body.length)
        self.ctl = LeapController(g, self.seq, p.motor.voltage, self.reg,
                                  leap.trigger_time if leap.trigger == "time" else None,
                                  sequence_b=self.seq_b,
                                  clock_start=config.run.clock_start(g.period),
                                  edge_trigger=edge,
                                  feedback=leap.feedback_settings(),
                                  sequence_grippy=grippy_sequence(leap, self.base))
        self.sensor = SharpGP2Y0A710(seed=config.run.seed)
        mount = RangerMount()
        self.ranger = ObstacleRanger(mount, mount.height(leap.running_height, p.body.thickness))
        m = sim.model
        self.ground = np.array([m.geom(n).id for n in GROUND_GEOMS[leap.scene]])
        self._is_ground = np.zeros(m.ngeom, dtype=bool)
        self._is_ground[self.ground] = True
        self.obstacle = np.array([m.geom(n).id for n in OBSTACLE_GEOMS[leap.scene]])
        self.obstacle_names = OBSTACLE_GEOMS[leap.scene]
        self._touch_adr = np.array([m.sensor_adr[m.sensor(TOUCH_SENSOR.format(g)).id]
                                    for g in self.obstacle_names], dtype=int)
        self._ground_adr = np.array([m.sensor_adr[m.sensor(GROUND_SENSOR.format(g)).id]
                                     for g in GROUND_GEOMS[leap.scene]], dtype=int)
        self._shell_adr = np.array([m.sensor_adr[m.sensor(SHELL_GROUND_SENSOR.format(g)).id]
                                    for g in GROUND_GEOMS[leap.scene]], dtype=int)
        ix = sim.index
        sd = sim.data.sensordata
        self._com, self._com_vel, self._quat = sd[ix.com_pos], sd[ix.com_vel], sd[ix.imu_quat]
        self._seen = np.zeros(len(self._touch_adr) + 2)
        self._robot_geoms = np.flatnonzero(sim.index.robot_geoms
                                           & (m.geom_contype | m.geom_conaffinity).astype(bool))
        body = p.body
        self._reach = body.length / 2 + 2.0 * p.leg.radius + CLEARANCE_CAP_M
        self._obstacle_far = self.obstacle_x + self.obstacle_depth
        self.clearance = CLEARANCE_CAP_M
        # the leap (trigger d_j before, then both steps) starts well inside this
        self._watch_from = self.obstacle_x - WATCH_BEFORE_M
        self.rec = TickRecord()
        self.touched: set[str] = set()
        self.failed, self.error, self.warnings = False, "", []
        self.trigger: Approach | None = None
        """The robot at its leap's trigger (the state the trigger tick's controller step
        saw), once the leap has started: what the model's prediction starts from."""

    def advance(self, n: int, stop=None, on_tick=None, on_step=None) -> bool:
        """Up to ``n`` control ticks (stop early when ``stop(controller)`` is true). False when
        the simulation diverged (recorded as a failed trial).

        Each tick is one :meth:`RobotSim.advance` whose ``watch`` reads the scene's contact
        sensors at every physics step: a touch of the obstacle, or of the ground, that begins
        and ends between two ticks counts (a tick-end contact list misses them). The watch
        also notes the tick's first and last physics state with a ground contact, the whole
        robot's state at the last one (its COM and velocity, pitch and pitch rate: a take-off
        at physics-step resolution) and the first state with the shell on the ground.

        ``on_tick(trial)``, if given, is called after each tick's step and bookkeeping: an
        observer (the lab's instruments) that may read the state but must not change it; the
        trial's physics and record are the same with or without it (a test checks).
        ``on_step()``, the same kind of observer, is called after every physics step with
        that step's contact forces solved (:meth:`RobotSim.advance`'s ``forces``)."""
        sim, ctl, sensor, ranger, rec = self.sim, self.ctl, self.sensor, self.ranger, self.rec
        d, ix = sim.data, sim.index
        front_off = self.config.params.body.length / 2
        root = ix.root_qpos
        sd = d.sensordata
        gyro_z = ix.imu_gyro.start + 2  # the IMU's yaw rate (body z)
        # sensordata addresses as Python ints (numpy scalars index a numpy array slower)
        touch = [int(a) for a in self._touch_adr]
        ground = [int(a) for a in self._ground_adr]
        shell = [int(a) for a in self._shell_adr]
        seen = self._seen  # per tick: obstacle touched (per geom), ground x range
        com, com_vel, quat = self._com, self._com_vel, self._quat  # live sensor views
        gyro_y = ix.imu_gyro.start + 1
        accel = ix.imu_accel  # the IMU's accelerometer (the leap's feedback, the floor)
        com_x = ix.com_pos.start
        substeps, h = sim.substeps, sim.model.opt.timestep
        # the whole robot's state at a ground contact: one copy of the sensordata span that
        # holds the COM, its velocity, the IMU quaternion and gyro (whatever lies between)
        blocks = (ix.com_pos, ix.com_vel, ix.imu_quat, ix.imu_gyro)
        lo_adr = min(b.start for b in blocks)
        span = sd[lo_adr:max(b.stop for b in blocks)]
        at = {name: b.start - lo_adr for name, b in zip(("com", "vel", "quat", "gyro"), blocks)}
        state = np.zeros(len(span))
        # per tick, the physics states (1 .. substeps) the watch saw: the first and last with
        # a ground contact (and the COM's x at the first), the first with the shell on the
        # ground
        k_now = k_first = k_last = k_shell = 0
        first_x = math.nan
        near = False
        # for the leap's feedback or the floor's reading, the accelerometer's mean over the
        # tick's physics steps where they are watched (an IMU's anti-alias low-pass: one
        # physics step's sample of a leg's impact aliases badly), else the tick's last sample
        # (the floor's reading at the start, far from the obstacle)
        reads_imu = ctl.needs_imu
        acc_sum = np.zeros(3)

        def watch() -> None:
            nonlocal k_now, k_first, k_last, k_shell, first_x
            k_now += 1
            if reads_imu:
                acc_sum[:] += sd[accel]
            if near:
                self.clearance = min(self.clearance, self._obstacle_distance())
            for k, adr in enumerate(touch):
                if sd[adr] > 0.0:
                    seen[k] = 1.0
            on = False
            for adr in ground:
                if sd[adr] > 0.0:
                    on = True
                    x = sd[adr + 1]
                    if not x >= seen[-2]:  # NaN-safe min / max
                        seen[-2] = x
                    if not x <= seen[-1]:
                        seen[-1] = x
            if on:
                if not k_first:
                    k_first = k_now
                    first_x = sd[com_x]
                k_last = k_now
                state[:] = span
                if not k_shell:
                    for adr in shell:
                        if sd[adr] > 0.0:
                            k_shell = k_now

        def contact_state() -> tuple:
            """(COM x, z, vx, vz, pitch, pitch rate) at the last state ``state`` copied."""
            c, v, q, g = at["com"], at["vel"], at["quat"], at["gyro"]
            w, x, y, z = state[q:q + 4].tolist()
            return (float(state[c]), float(state[c + 2]), float(state[v]), float(state[v + 2]),
                    math.asin(min(1.0, max(-1.0, 2.0 * (w * y - z * x)))),
                    float(state[g + 1]))

        try:
            for _ in range(n):
                if stop is not None and stop(ctl):
                    return True
                t = d.time
                pitch = sim.pitch()
                reading = sensor.update(t, sim.rangefinder())
                front = ranger.front_distance(reading, pitch) if sensor.fresh else None
                edge = None
                if self.down_sensor is not None:
                    down = self.down_sensor.update(t, sim.down_rangefinder())
                    edge = self.edge_finder.update(t, down, self.down_sensor.fresh, pitch)
                imu = None
                if reads_imu:
                    a = acc_sum / k_now if k_now else sd[accel]
                    imu = ImuReading(pitch, float(sd[gyro_y]), tuple(a.tolist()))
                    acc_sum[:] = 0.0
                d.ctrl[:] = ctl.step(t, sim.hip_angles(), sim.hip_speeds(), front,
                                     sensor.fresh, sd[gyro_z], edge, imu)
                if self.trigger is None and ctl.leap_reference is not None:
                    self.trigger = self._approach(t)
                seen[:] = 0.0
                seen[-2:] = math.nan
                k_now = k_first = k_last = k_shell = 0
                x_now = d.qpos[root]
                near = self._near_obstacle(x_now)
                # far from the obstacle nothing can touch it and no leap flight happens: the
                # plain step (the same trajectory) without the per-step watch
                watched = x_now >= self._watch_from
                sim.advance(substeps, watch if watched else None, on_step)
                if seen[:-2].any():
                    for k in np.flatnonzero(seen[:-2]):
                        self.touched.add(self.obstacle_names[k])
                cx, cy, cz = com.tolist()
                vx, _, vz = com_vel.tolist()
                qw, qx, qy, qz = quat.tolist()
                rec.y.append(cy)
                rec.yaw.append(math.atan2(2.0 * (qw * qz + qx * qy),
                                          1.0 - 2.0 * (qy * qy + qz * qz)))
                rec.t.append(d.time)
                rec.x.append(cx)
                rec.z.append(cz)
                rec.vx.append(vx)
                rec.vz.append(vz)
                rec.pitch.append(sim.pitch())
                rec.rate.append(sd[gyro_y])
                rec.up.append(sim.upright())
                rec.front.append(d.qpos[root] + front_off)
                lo, hi = float(seen[-2]), float(seen[-1])
                nc = d.ncon  # every ground contact of the tick's end (the sensors: the deepest)
                end_on = False
                if nc:
                    on_ground = self._is_ground[d.contact.geom[:nc]].any(axis=1)
                    if on_ground.any():
                        end_on = True
                        xs = d.contact.pos[:nc, 0][on_ground]
                        lo, hi = min(lo, float(xs.min())), max(hi, float(xs.max()))
                        if math.isnan(lo):
                            lo, hi = float(xs.min()), float(xs.max())
                rec.ground_lo.append(lo)
                rec.ground_hi.append(hi)
                t_tick = d.time - substeps * h  # the tick's start: state k at t_tick + k h
                if k_last:
                    rec.ground_first.append(t_tick + k_first * h)
                    rec.ground_first_x.append(first_x)
                    rec.ground_last.append(t_tick + k_last * h)
                    rec.last_contact.append(contact_state())
                elif end_on:
                    # no watch (or a tick-end contact the sensors did not count): the tick's end
                    rec.ground_first.append(d.time)
                    rec.ground_first_x.append(cx)
                    rec.ground_last.append(d.time)
                    state[:] = span
                    rec.last_contact.append(contact_state())
                else:
                    rec.ground_first.append(math.nan)
                    rec.ground_first_x.append(math.nan)
                    rec.ground_last.append(math.nan)
                    rec.last_contact.append(None)
                if not k_shell and not watched and any(sd[adr] > 0.0 for adr in shell):
                    k_shell = substeps
                rec.shell_first.append(t_tick + k_shell * h if k_shell else math.nan)
                if on_tick is not None:
                    on_tick(self)
        except SimulationDiverged as exc:
            self.failed, self.error, self.warnings = True, str(exc), exc.warnings
            return False
        return True

    def _approach(self, t: float) -> Approach:
        """The trigger tick's state (before its physics steps) as an :class:`Approach`."""
        d = self.sim.data
        front = float(d.qpos[self.sim.index.root_qpos]) + self.config.params.body.length / 2
        return Approach(self.leap.start_distance, self.config.run.seed, float(t),
                        self.ctl.lead_tripod, tuple(map(float, self.ctl.trigger_clock_angles)),
                        tuple(map(float, d.qpos)), tuple(map(float, d.qvel)),
                        float(self.obstacle_x), float(self.obstacle_x - front))

    def move_obstacle(self, x: float) -> None:
        """Put the obstacle's near face at ``x`` [m] (no recompile; an optimiser's shift)."""
        place_obstacle(self.sim.model, self.leap.scene, x)
        self.obstacle_x = x
        self._obstacle_far = x + self.obstacle_depth
        self._watch_from = x - WATCH_BEFORE_M

    def _near_obstacle(self, x: float) -> bool:
        """The chassis frame within reach of the obstacle along x (the robot's half length
        plus a leg beyond either face)."""
        return self.obstacle_x - self._reach <= x <= self._obstacle_far + self._reach

    def _obstacle_distance(self) -> float:
        """Smallest distance [m] between any robot geom and any obstacle geom, now (negative:
        penetration), capped at :data:`CLEARANCE_CAP_M`."""
        m, d = self.sim.model, self.sim.data
        best = CLEARANCE_CAP_M
        robot = self._robot_geoms
        for o in self.obstacle:
            # a geom whose bounding sphere is farther than the cap from the obstacle's box
            # cannot come closer: skip it (the same minimum, a few distance calls a step)
            local = (d.geom_xpos[robot] - d.geom_xpos[o]) @ d.geom_xmat[o].reshape(3, 3)
            box = m.geom_aabb[o]
            gap = np.maximum(np.abs(local - box[:3]) - box[3:], 0.0)
            near = np.sqrt((gap * gap).sum(axis=1)) - m.geom_rbound[robot] <= CLEARANCE_CAP_M
            for g in robot[near].tolist():
                best = min(best, mujoco.mj_geomDistance(m, d, g, int(o), CLEARANCE_CAP_M,
                                                        None))
        return best

    def snapshot(self) -> dict:
        d = self.sim.data
        return {"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "act": d.act.copy(),
                "warm": d.qacc_warmstart.copy(), "ctrl": d.ctrl.copy(), "time": d.time, "ctl": copy.deepcopy(self.ctl),
                "sensor": copy.deepcopy(self.sensor), "n": len(self.rec.t),
                "down": copy.deepcopy((self.down_sensor, self.edge_finder)),
                "touched": set(self.touched), "clearance": self.clearance,
                "trigger": self.trigger}

    def restore(self, snap: dict, sequence: LeapSequence | None = None,
                tripod: str = "both") -> None:
        """Back to ``snap``; ``sequence``, if given, replaces the sequence of leaps led by
        ``tripod`` (A, B, or both) on every floor (a grippy floor's too: a refinement runs
        its candidate)."""
        d = self.sim.data
        d.qpos[:], d.qvel[:], d.act[:] = snap["qpos"], snap["qvel"], snap["act"]
        d.time = snap["time"]
        d.ctrl[:] = snap["ctrl"]
        mujoco.mj_forward(self.sim.model, d)
        d.qacc_warmstart[:] = snap["warm"]
        self.ctl = copy.deepcopy(snap["ctl"])
        if sequence is not None and tripod in ("A", "both"):
            self.ctl.sequence = self.seq = sequence
        if sequence is not None and tripod in ("B", "both"):
            self.ctl.sequence_b = self.seq_b = sequence
        if sequence is not None:
            self.ctl.sequence_grippy = None
        self.sensor = copy.deepcopy(snap["sensor"])
        self.down_sensor, self.edge_finder = copy.deepcopy(snap["down"])
        n = snap["n"]
        for f in fields(TickRecord):
            del getattr(self.rec, f.name)[n:]
        self.touched = set(snap["touched"])
        self.clearance = snap["clearance"]
        self.trigger = snap["trigger"]
        self.failed, self.error, self.warnings = False, "", []

    def result(self, predict: bool = False) -> LeapTrialResult:
        """The trial record; ``predict``: with the model's prediction of this leap from its
        trigger (a hurdle leap: ``model_takeoff``, ``model_prediction``; half a second the
        first time in a process, some 50 ms after)."""
        leap = self.leap
        result = LeapTrialResult(scene=leap.scene, start_distance=leap.start_distance)
        result.failed, result.error, result.warnings = self.failed, self.error, self.warnings
        result.touched_obstacle = sorted(self.touched)
        result.obstacle_clearance = float(self.clearance)
        result.transitions = self.ctl.transitions
        result.d_m = self.ctl.d_m
        result.lead_tripod = self.ctl.lead_tripod
        if self.ctl.floor_reading is not None:
            result.floor = self.ctl.floor_reading
        result.regulation = regulation_record(self.ctl.transitions,
                                               self.config.gait.slow_angle_deg)
        result.duration = self.rec.t[-1] if self.rec.t else 0.0
        near = self.obstacle_x
        far = near + self.obstacle_depth
        used = self.ctl.written_sequence(self.ctl.lead_tripod)
        analyse(result, self.rec, self.ctl, used, near, far,
                self.reg.speed if self.reg else nominal_speed(leap, self.config.gait))
        self._fail_if_ended_before_the_trigger(result)
        if leap.model_design and (used is self.seq or used is self.seq_b):  # the design's leap
            try:
                design = json.loads((self.base / leap.model_design).read_text())
                steps = design_for_lead(design, self.ctl.lead_tripod)
                result.design_takeoff = {k: steps[k]["takeoff"] for k in ("first", "second")}
            except (OSError, KeyError, ValueError) as exc:
                raise HexleapError(f"[leap] model_design {leap.model_design}: {exc}") from None
        if predict and self.trigger is not None and leap.scene == "hurdle":
            self._predict(result, used)
        result.wall_time_s = time.perf_counter() - self.wall0
        return result

    def _predict(self, result: LeapTrialResult, sequence: LeapSequence) -> None:
        """The model's prediction into ``result``; a model that cannot run is a warning of
        the record, never the trial's failure."""
        try:
            pred = predict_from_trigger(self.config, self.sim.model, self.trigger, sequence)
        except Exception as exc:  # noqa: BLE001 -- the model's failure is not the trial's
            # a new list: the record's warnings are the trial's own list until here
            result.warnings = [*result.warnings,
                               f"the model's prediction: {type(exc).__name__}: {exc}"]
            return
        result.model_takeoff = pred.pop("takeoff")
        result.model_prediction = pred

    def _fail_if_ended_before_the_trigger(self, result: LeapTrialResult) -> None:
        """A trial that ended while the robot was still short of the obstacle, its leap not
        triggered, tested no leap: a failed trial with that reason (a short ``duration``),
        not a leap that did not clear. A robot that reached the obstacle untriggered did
        test it (the leap failed): that is a trial that did not clear."""
        if result.failed or any(tr["state"] == FIRST_STEP for tr in self.ctl.transitions):
            return
        front = self.rec.front[-1] if self.rec.front else -math.inf
        if front < self.obstacle_x:
            result.failed = True
            result.error = (f"ended at {result.duration:.3g} s, before the leap's trigger "
                            f"(the robot's front {self.obstacle_x - front:.2f} m before the "
                            f"{self.leap.scene}): a longer duration is needed")


def run_leap_trial(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
                   duration: float | None = None, sequence: LeapSequence | None = None,
                   model: mujoco.MjModel | None = None) -> LeapTrialResult:
    """One trial; a divergence gives a failed record with what was measured so far."""
    trial = LeapTrial(config, leap, base, sequence, model)
    duration = config.run.duration if duration is None else duration
    trial.advance(int(round(duration / trial.sim.control_dt)))
    return trial.result(predict=True)
