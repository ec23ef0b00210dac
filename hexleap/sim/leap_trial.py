"""The autonomous leap trial: run toward the obstacle, regulate, leap, land, run on.

An experiment TOML with a ``[leap]`` table (``experiments/hurdle.toml``, ``ditch.toml``) runs
this instead of plain running. The robot starts at rest with its front ``start_distance`` m
before the obstacle's near face; :class:`~hexleap.control.leap_controller.LeapController`
does the rest from the rangefinder (hurdle) or by time (ditch). Every control tick records the
body state and which robot geoms touch the ground or the obstacle; :func:`analyse` turns that
into the trial record (:class:`LeapTrialResult`, the ``--json`` of ``hexleap sim run``):

* ``cleared``: no robot geom touched the obstacle (hurdle; ditch walls or floor) at any
  physics step of the whole trial (the scene's contact sensors, read between ticks too), the second step's flight passed it (every ground contact before that flight's
  lift-off lies before the obstacle's near face, every one at the landing beyond its far face:
  no leg on the ground in between, the paper's leap, not a step over), and the robot landed
  upright (body up within 30 deg of vertical at landing and never beyond 60 deg after).
* ``second_flight_s``, ``first_step_distance``, ``second_step_distance`` (COM travel,
  touch-down to touch-down, m: the first step from the trigger, tripod A's touch-down, to the
  second touch-down; the second from there to the landing), ``landing_pitch_deg`` (paper sign: + = head down),
  ``resumed_running`` (ran on >= 1 s after landing, upright, at >= half the nominal speed
  along its path), ``heading_change_deg`` (the robot may land turned),
  ``d_j`` (front of the robot to the obstacle at the leap's trigger), ``transitions``,
  ``robot_takeoff`` (first and second step) and ``model_takeoff`` (the design's prediction).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Mapping

import mujoco
import numpy as np

from hexleap.control.leap_controller import (FIRST_STEP, LeapController, RegulationSettings,
                                             plan_entry, sequence_from_knots)
from hexleap.errors import HexleapError
from hexleap.files import read_toml
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.planning.stride_regulator import StrideMap, strides_needed
from hexleap.config_tables import from_table as _from_table
from hexleap.robot.scenes import (DITCH_WIDTH_M, GROUND_GEOMS, GROUND_SENSOR, HURDLE_DEPTH_M,
                                  OBSTACLE_GEOMS, TOUCH_SENSOR, compile_obstacle_scene,
                                  place_obstacle)
from hexleap.sensors.rangefinder import ObstacleRanger, RangerMount, SharpGP2Y0A710
from hexleap.sim.config import ExperimentConfig, config_from_dict
from hexleap.sim.simulation import RobotSim, SimulationDiverged

UPRIGHT_LANDING = math.cos(math.radians(30.0))
"""Landed upright: body up within 30 deg of world up at the landing tick."""
UPRIGHT_AFTER = math.cos(math.radians(60.0))
"""... and never beyond 60 deg afterwards (a roll-over is a fall)."""
RESUME_TIME_S = 1.0
"""Resumed running: at least this long running on after the landing [s]."""
RESUME_SPEED_FRACTION = 0.5
"""... at no less than this fraction of the nominal running speed."""
CLEARANCE_CAP_M = 0.1
"""Clearance above this [m] is reported as this (the distance search stops there)."""
WATCH_BEFORE_M = 1.5
"""Contacts are watched at every physics step from this far before the obstacle [m] (the
chassis frame; the leap's trigger comes at d_j < 0.5 m, its steps after it)."""
MIN_FLIGHT_S = 0.004
"""An airborne interval shorter than this (two ticks) is contact chatter, not a flight."""


@dataclass(frozen=True)
class LeapSettings:
    """The ``[leap]`` table of an experiment TOML."""

    scene: str = "hurdle"
    """``hurdle`` or ``ditch`` (:mod:`hexleap.robot.scenes`)."""
    start_distance: float = 3.0
    """Front of the robot to the obstacle's near face at the start [m]."""
    sequence: str = ""
    """The leap sequence file (.json/.toml), relative to the config; empty: the knots below."""
    sequence_b: str = ""
    """The sequence for leaps led by tripod B (file, relative to the config; the controller
    mirrors it). The running gait alternates between two touch-down states (docs/leap.md,
    "The two tripods' touch-down states"), so each may have its own; empty: ``sequence``
    mirrored for both."""
    knots: tuple = ()
    """SequenceKnots as a list (used when ``sequence`` is empty)."""
    d_j: float = 0.32
    """Front of the robot to the obstacle at the leap's trigger [m] (the regulation target)."""
    d_j_b: float = 0.0
    """The regulation target of leaps led by tripod B [m] (each lead tripod's sequence starts
    from its own touch-down state, so from its own distance); 0: ``d_j`` for both."""
    trigger: str = "range"
    """``range`` (rangefinder + stride regulation) or ``time``."""
    trigger_time: float = 2.0
    """With ``trigger = "time"``: the leap starts at tripod A's first touch-down after this [s]."""
    p_inc: float = 0.12
    p_dec: float = 0.28
    stride_map: tuple = (0.00187061, 0.0448957, 0.11, 0.17)
    """The robot's stride map: slope [m/deg], offset [m], valid stride range [m]."""
    spread_lead_strides: bool = False
    """Regulate the lead strides too: the length change spread over every stride from the
    measurement to D (RegulationSettings)."""
    replan_min_strides: int = 0
    """Closed-loop regulation: re-measure and re-plan the regulated strides' angle while at
    least this many are left to set (0: the paper's one-shot plan; RegulationSettings)."""
    slack_strides: int = 2
    """Extra strides in the detection distance (a detection, or a rejected first
    measurement, can come a period late; RegulationSettings)."""
    running_height: float = 0.116
    """The robot's running chassis height [m] (the ranger's geometry)."""
    model_design: str = ""
    """``hexleap plan leap --out`` JSON (relative to the config): its predicted take-off
    states go into the record beside the robot's (``model_takeoff``)."""
    sweep_starts: tuple = ()
    """A sweep: one trial per start distance [m] (with ``sweep_seeds``, one seed each)."""
    sweep_seeds: tuple = ()
    """Seeds of the sweep's trials (rangefinder noise and ``[run] initial_noise``)."""

    def __post_init__(self) -> None:
        if self.scene not in ("hurdle", "ditch"):
            raise HexleapError(f"[leap] scene = {self.scene!r}; known: hurdle, ditch")
        if self.trigger not in ("range", "time"):
            raise HexleapError(f"[leap] trigger = {self.trigger!r}; known: range, time")
        if self.scene == "ditch" and self.trigger == "range":
            raise HexleapError("[leap] the IR sensor cannot see a ditch: use trigger = \"time\"")
        if not (0.5 <= self.start_distance <= 20.0):
            raise HexleapError(f"[leap] start_distance = {self.start_distance!r} m must be in "
                               "0.5-20 m")
        if not (0.0 < self.d_j < 2.0):
            raise HexleapError(f"[leap] d_j = {self.d_j!r} m must be in (0, 2) m")
        if not (self.d_j_b == 0.0 or 0.0 < self.d_j_b < 2.0):
            raise HexleapError(f"[leap] d_j_b = {self.d_j_b!r} m must be in (0, 2) m (0: d_j)")
        if len(self.stride_map) != 4:
            raise HexleapError("[leap] stride_map must be [slope, offset, stride_min, stride_max]")
        try:  # the regulator's own rule for p_inc and p_dec (eq. 15)
            strides_needed(self.p_inc, self.p_dec)
        except HexleapError as exc:
            raise HexleapError(f"[leap] {exc}") from None
        if not isinstance(self.spread_lead_strides, bool):
            raise HexleapError(f"[leap] spread_lead_strides = {self.spread_lead_strides!r} "
                               "must be true or false")
        for name in ("replan_min_strides", "slack_strides"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or not 0 <= v <= 50:
                raise HexleapError(f"[leap] {name} = {v!r} must be a whole number of strides "
                                   "in 0-50")

    def sequence_file(self, tripod: str = "A") -> str:
        """The sequence file of leaps led by ``tripod``: B's ``sequence_b`` where there is
        one, else ``sequence`` (empty: the knots)."""
        if tripod not in ("A", "B"):
            raise HexleapError(f"tripod must be 'A' or 'B', got {tripod!r}")
        return self.sequence_b if tripod == "B" and self.sequence_b else self.sequence


@dataclass
class LeapTrialResult:
    cleared: bool = False
    failed: bool = False
    error: str = ""
    scene: str = ""
    start_distance: float = 0.0
    d_j: float | None = None
    second_flight_s: float | None = None
    first_flight_s: float | None = None
    first_step_distance: float | None = None
    second_step_distance: float | None = None
    landing_pitch_deg: float | None = None
    resumed_running: bool = False
    resumed_speed: float | None = None
    """Speed along its path over the last second [m/s]."""
    heading_change_deg: float | None = None
    """Yaw from the trigger to the end [deg] (+ = to the left)."""
    touched_obstacle: list = field(default_factory=list)
    passed_in_flight: bool = False
    landed_upright: bool = False
    obstacle_clearance: float | None = None
    """Smallest distance [m] between the robot's colliding geoms and the obstacle's over the
    trial, at every physics step near it (negative: penetration; capped at 0.1 m)."""
    d_m: float | None = None
    lead_tripod: str | None = None
    """The tripod whose touch-down triggered the leap (its own sequence ran: ``sequence`` for
    A, ``sequence_b`` for B where the config has one)."""
    transitions: list = field(default_factory=list)
    regulation: dict = field(default_factory=dict)
    """The stride regulation as run: ``strides`` (regulated, after ``lead_strides`` ordinary
    ones), ``target_d_j`` (what it regulated to: d_j, or d_j_b for a B-led plan),
    ``planned_angle_deg`` (the first plan's slow-swing angle), ``final_angle_deg``
    (after the closed-loop re-plans), ``change`` (``shortened``/``lengthened``/``nominal``
    against the gait's angle), ``replans`` applied and ``replans_rejected``; empty when the
    leap was triggered by time or the regulation never started."""
    robot_takeoff: dict = field(default_factory=dict)
    model_takeoff: dict = field(default_factory=dict)
    duration: float = 0.0
    wall_time_s: float = 0.0
    warnings: list = field(default_factory=list)

    def to_dict(self) -> dict:
        return _plain(asdict(self))


def _plain(x):
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, float)):
        return None if not math.isfinite(float(x)) else round(float(x), 5)
    if isinstance(x, np.integer):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


def load_leap_config(path: str | Path) -> tuple[ExperimentConfig, LeapSettings, Path]:
    """An experiment TOML with a ``[leap]`` table: (robot config, leap settings, its folder)."""
    path = Path(path)
    data = dict(read_toml(path, "config file"))
    if "leap" not in data:
        raise HexleapError(f"{path}: no [leap] table (not a leap experiment)")
    try:
        table = data.pop("leap")
        leap = _from_table(LeapSettings, table, "leap")
        leap = _fix_tuples(leap, table)
        return config_from_dict(data, path.parent), leap, path.parent
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None


def _fix_tuples(leap: LeapSettings, table: Mapping[str, Any]) -> LeapSettings:
    from dataclasses import replace
    for key in ("knots", "stride_map", "sweep_starts", "sweep_seeds"):
        if key in table:
            v = table[key]
            if not all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
                raise HexleapError(f"[leap] {key} must be a list of numbers")
            conv = int if key == "sweep_seeds" else float
            leap = replace(leap, **{key: tuple(conv(x) for x in v)})
    return leap


def leap_config_from_dict(data: Mapping[str, Any], base: Path
                          ) -> tuple[ExperimentConfig, LeapSettings]:
    """An experiment's tables (as :func:`load_leap_config` reads them from a file) with a
    ``[leap]`` table: the robot config and the leap settings (relative paths from ``base``)."""
    data = dict(data)
    if "leap" not in data:
        raise HexleapError("no [leap] table (not a leap experiment)")
    table = data.pop("leap")
    leap = _fix_tuples(_from_table(LeapSettings, table, "leap"), table)
    return config_from_dict(data, Path(base)), leap


def has_leap_table(path: str | Path) -> bool:
    return "leap" in read_toml(path, "config file")


def leap_sequence(config: ExperimentConfig, leap: LeapSettings, base: Path,
                  tripod: str = "A") -> LeapSequence:
    """The sequence of leaps led by ``tripod`` (as written, led by A: the controller mirrors
    it for B). B's is ``sequence_b`` where the config names one, else A's."""
    path = leap.sequence_file(tripod)
    if path:
        return LeapSequence.load(base / path)
    if not leap.knots:
        raise HexleapError("[leap] needs a sequence file or knots")
    return sequence_from_knots(SequenceKnots.from_vector(leap.knots), config.gait)


@dataclass
class _Record:
    t: list = field(default_factory=list)
    x: list = field(default_factory=list)
    z: list = field(default_factory=list)
    vx: list = field(default_factory=list)
    vz: list = field(default_factory=list)
    pitch: list = field(default_factory=list)
    rate: list = field(default_factory=list)
    up: list = field(default_factory=list)
    front: list = field(default_factory=list)
    ground_lo: list = field(default_factory=list)   # smallest x of a ground contact, nan: none
    ground_hi: list = field(default_factory=list)
    y: list = field(default_factory=list)
    yaw: list = field(default_factory=list)


class LeapTrial:
    """One trial, steppable: ``advance()`` runs control ticks, ``snapshot()``/``restore()``
    let an optimiser replay the leap from one approach (same scene, sensor, controller)."""

    def __init__(self, config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
                 sequence: LeapSequence | None = None,
                 model: mujoco.MjModel | None = None,
                 sequence_b: LeapSequence | None = None) -> None:
        """``sequence`` / ``sequence_b``: the leaps led by tripod A / B (default: the
        config's; ``sequence`` given alone serves both, as it did before ``sequence_b``)."""
        self.wall0 = time.perf_counter()
        self.config, self.leap, self.base = config, leap, Path(base)
        p = config.params
        self.obstacle_x = p.body.length / 2 + leap.start_distance
        if model is None:
            model = compile_obstacle_scene(leap.scene, p, config.model, self.obstacle_x)
        place_obstacle(model, leap.scene, self.obstacle_x)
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
                                          leap.p_dec, d_j_b=leap.d_j_b or None,
                                          slack_strides=leap.slack_strides,
                                          spread_lead_strides=leap.spread_lead_strides,
                                          replan_min_strides=leap.replan_min_strides)
        self.ctl = LeapController(g, self.seq, p.motor.voltage, self.reg,
                                  leap.trigger_time if leap.trigger == "time" else None,
                                  sequence_b=self.seq_b,
                                  clock_start=config.run.clock_start(g.period))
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
        self._seen = np.zeros(len(self._touch_adr) + 2)
        self._robot_geoms = np.flatnonzero(sim.index.robot_geoms
                                           & (m.geom_contype | m.geom_conaffinity).astype(bool))
        body = p.body
        self._reach = body.length / 2 + 2.0 * p.leg.radius + CLEARANCE_CAP_M
        self._obstacle_far = self.obstacle_x + (HURDLE_DEPTH_M if leap.scene == "hurdle"
                                                else DITCH_WIDTH_M)
        self.clearance = CLEARANCE_CAP_M
        # the leap (trigger d_j before, then both steps) starts well inside this
        self._watch_from = self.obstacle_x - WATCH_BEFORE_M
        self.rec = _Record()
        self.touched: set[str] = set()
        self.failed, self.error, self.warnings = False, "", []

    def advance(self, n: int, stop=None, on_tick=None) -> bool:
        """Up to ``n`` control ticks (stop early when ``stop(controller)`` is true). False when
        the simulation diverged (recorded as a failed trial).

        Each tick is one :meth:`RobotSim.advance` whose ``watch`` reads the scene's contact
        sensors at every physics step: a touch of the obstacle, or of the ground, that begins
        and ends between two ticks counts (a tick-end contact list misses them).

        ``on_tick(trial)``, if given, is called after each tick's step and bookkeeping: an
        observer (the lab's instruments) that may read the state but must not change it; the
        trial's physics and record are the same with or without it (a test checks)."""
        sim, ctl, sensor, ranger, rec = self.sim, self.ctl, self.sensor, self.ranger, self.rec
        d, ix = sim.data, sim.index
        front_off = self.config.params.body.length / 2
        root, dof = ix.root_qpos, ix.root_dof
        sd = d.sensordata
        touch, ground = self._touch_adr, self._ground_adr
        seen = self._seen  # per tick: obstacle touched (per geom), ground x range
        substeps = sim.substeps

        near = [False]

        def watch() -> None:
            if near[0]:
                self.clearance = min(self.clearance, self._obstacle_distance())
            for k, adr in enumerate(touch):
                if sd[adr] > 0.0:
                    seen[k] = 1.0
            for adr in ground:
                if sd[adr] > 0.0:
                    x = sd[adr + 1]
                    if not x >= seen[-2]:  # NaN-safe min / max
                        seen[-2] = x
                    if not x <= seen[-1]:
                        seen[-1] = x

        try:
            for _ in range(n):
                if stop is not None and stop(ctl):
                    return True
                t = d.time
                pitch = sim.pitch()
                reading = sensor.update(t, sim.rangefinder())
                front = ranger.front_distance(reading, pitch) if sensor.fresh else None
                d.ctrl[:] = ctl.step(t, sim.hip_angles(), sim.hip_speeds(), front,
                                     sensor.fresh)
                seen[:] = 0.0
                seen[-2:] = math.nan
                x_now = d.qpos[root]
                near[0] = self._near_obstacle(x_now)
                # far from the obstacle nothing can touch it and no leap flight happens: the
                # plain step (the same trajectory) without the per-step watch
                sim.advance(substeps, watch if x_now >= self._watch_from else None)
                if seen[:-2].any():
                    for k in np.flatnonzero(seen[:-2]):
                        self.touched.add(self.obstacle_names[k])
                x, y, z = d.qpos[root:root + 3].tolist()
                qw, qx, qy, qz = d.qpos[root + 3:root + 7].tolist()
                rec.y.append(y)
                rec.yaw.append(math.atan2(2.0 * (qw * qz + qx * qy),
                                          1.0 - 2.0 * (qy * qy + qz * qz)))
                vx, _, vz, _, rate, _ = d.qvel[dof:dof + 6].tolist()
                rec.t.append(d.time)
                rec.x.append(x)
                rec.z.append(z)
                rec.vx.append(vx)
                rec.vz.append(vz)
                rec.pitch.append(sim.pitch())
                rec.rate.append(rate)
                rec.up.append(sim.upright())
                rec.front.append(x + front_off)
                lo, hi = float(seen[-2]), float(seen[-1])
                nc = d.ncon  # every ground contact of the tick's end (the sensors: the deepest)
                if nc:
                    on_ground = self._is_ground[d.contact.geom[:nc]].any(axis=1)
                    if on_ground.any():
                        xs = d.contact.pos[:nc, 0][on_ground]
                        lo, hi = min(lo, float(xs.min())), max(hi, float(xs.max()))
                        if math.isnan(lo):
                            lo, hi = float(xs.min()), float(xs.max())
                rec.ground_lo.append(lo)
                rec.ground_hi.append(hi)
                if on_tick is not None:
                    on_tick(self)
        except SimulationDiverged as exc:
            self.failed, self.error, self.warnings = True, str(exc), exc.warnings
            return False
        return True

    def move_obstacle(self, x: float) -> None:
        """Put the obstacle's near face at ``x`` [m] (no recompile; an optimiser's shift)."""
        place_obstacle(self.sim.model, self.leap.scene, x)
        self.obstacle_x = x
        self._obstacle_far = x + (HURDLE_DEPTH_M if self.leap.scene == "hurdle"
                                  else DITCH_WIDTH_M)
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
        import copy
        d = self.sim.data
        return {"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "act": d.act.copy(),
                "warm": d.qacc_warmstart.copy(), "ctrl": d.ctrl.copy(), "time": d.time, "ctl": copy.deepcopy(self.ctl),
                "sensor": copy.deepcopy(self.sensor), "n": len(self.rec.t),
                "touched": set(self.touched), "clearance": self.clearance}

    def restore(self, snap: dict, sequence: LeapSequence | None = None,
                tripod: str = "both") -> None:
        """Back to ``snap``; ``sequence``, if given, replaces the sequence of leaps led by
        ``tripod`` (A, B, or both)."""
        import copy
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
        self.sensor = copy.deepcopy(snap["sensor"])
        n = snap["n"]
        for f in fields(_Record):
            del getattr(self.rec, f.name)[n:]
        self.touched = set(snap["touched"])
        self.clearance = snap["clearance"]
        self.failed, self.error, self.warnings = False, "", []

    def result(self) -> LeapTrialResult:
        leap = self.leap
        result = LeapTrialResult(scene=leap.scene, start_distance=leap.start_distance)
        result.failed, result.error, result.warnings = self.failed, self.error, self.warnings
        result.touched_obstacle = sorted(self.touched)
        result.obstacle_clearance = float(self.clearance)
        result.transitions = self.ctl.transitions
        result.d_m = self.ctl.d_m
        result.lead_tripod = self.ctl.lead_tripod
        result.regulation = _regulation_record(self.ctl.transitions,
                                               self.config.gait.slow_angle_deg)
        result.duration = self.rec.t[-1] if self.rec.t else 0.0
        near = self.obstacle_x
        far = near + (HURDLE_DEPTH_M if leap.scene == "hurdle" else DITCH_WIDTH_M)
        used = self.seq_b if self.ctl.lead_tripod == "B" else self.seq
        analyse(result, self.rec, self.ctl, used, near, far,
                self.reg.speed if self.reg else _nominal_speed(leap, self.config.gait))
        if leap.model_design:
            import json
            try:
                design = json.loads((self.base / leap.model_design).read_text())
                result.model_takeoff = {k: design[k]["takeoff"] for k in ("first", "second")}
            except (OSError, KeyError, ValueError) as exc:
                raise HexleapError(f"[leap] model_design {leap.model_design}: {exc}") from None
        result.wall_time_s = time.perf_counter() - self.wall0
        return result


def _regulation_record(transitions: list, nominal_deg: float) -> dict:
    """:attr:`LeapTrialResult.regulation` from the controller's log."""
    plan = plan_entry(transitions)
    if plan is None:
        return {}
    applied = [tr for tr in transitions if tr.get("replan") == "applied"]
    angle = plan["slow_swing_angle_deg"]
    change = ("nominal" if abs(angle - nominal_deg) < 1e-6
              else "shortened" if angle < nominal_deg else "lengthened")
    return {"strides": plan["strides"], "lead_strides": plan["lead_strides"],
            "target_d_j": plan.get("d_j"),
            "planned_angle_deg": angle,
            "final_angle_deg": applied[-1]["slow_swing_angle_deg"] if applied else angle,
            "change": change, "replans": len(applied),
            "replans_rejected": sum(tr.get("replan") == "rejected" for tr in transitions)}


def run_leap_trial(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
                   duration: float | None = None, sequence: LeapSequence | None = None,
                   model: mujoco.MjModel | None = None) -> LeapTrialResult:
    """One trial; a divergence gives a failed record with what was measured so far."""
    trial = LeapTrial(config, leap, base, sequence, model)
    duration = config.run.duration if duration is None else duration
    trial.advance(int(round(duration / trial.sim.control_dt)))
    return trial.result()


def run_sweep(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
              duration: float | None = None) -> dict:
    """One trial per sweep start (and seed): the records and a summary (cleared count, d_j
    mean and spread, landing pitch range)."""
    from dataclasses import replace
    starts = leap.sweep_starts
    seeds = leap.sweep_seeds or tuple([config.run.seed] * len(starts))
    if len(seeds) != len(starts):
        raise HexleapError(f"[leap] sweep_seeds has {len(seeds)} seeds for {len(starts)} starts")
    seq, seq_b = leap_sequence(config, leap, base), leap_sequence(config, leap, base, "B")
    model = None
    rows = []
    for sd, seed in zip(starts, seeds):
        c = config.with_changes(run={"seed": seed})
        trial = LeapTrial(c, replace(leap, start_distance=sd), base, seq, model, seq_b)
        model = trial.sim.model  # one compiled scene for the whole sweep
        trial.advance(int(round((c.run.duration if duration is None else duration)
                                / trial.sim.control_dt)))
        rows.append(trial.result().to_dict() | {"seed": seed})
    dj = np.array([r["d_j"] for r in rows if r["d_j"] is not None])
    # d_j against the target its own plan regulated to (two leads, two targets)
    err = np.array([r["d_j"] - r["regulation"]["target_d_j"] for r in rows
                    if r["d_j"] is not None and r["regulation"].get("target_d_j") is not None])
    lp = [r["landing_pitch_deg"] for r in rows if r["landing_pitch_deg"] is not None]
    summary = {"trials": len(rows), "cleared": sum(r["cleared"] for r in rows),
               "resumed_running": sum(r["resumed_running"] for r in rows),
               "d_j_mean": float(dj.mean()) if len(dj) else None,
               "d_j_std": float(dj.std(ddof=1)) if len(dj) > 1 else None,
               "d_j_error_std": float(err.std(ddof=1)) if len(err) > 1 else None,
               "d_j_error_max": float(np.abs(err).max()) if len(err) else None,
               "start_span": float(max(starts) - min(starts)),
               "cleared_by_lead": {lead: [sum(r["cleared"] for r in rows
                                              if r["lead_tripod"] == lead),
                                          sum(r["lead_tripod"] == lead for r in rows)]
                                   for lead in ("A", "B")},
               "cleared_by_regulation": {
                   change: [sum(r["cleared"] for r in rows
                                if r["regulation"].get("change") == change),
                            sum(r["regulation"].get("change") == change for r in rows)]
                   for change in ("shortened", "lengthened", "nominal")},
               "landing_pitch_deg_range": [min(lp), max(lp)] if lp else None}
    return {"summary": _plain(summary), "trials": rows}


def _nominal_speed(leap: LeapSettings, g) -> float:
    slope, offset, _, _ = leap.stride_map
    return (slope * g.slow_angle_deg + offset) / (g.period / 2)


def _intervals(mask: np.ndarray) -> list[tuple[int, int]]:
    """[start, end) index pairs of the runs of True."""
    m = np.concatenate([[False], mask, [False]]).astype(int)
    dm = np.diff(m)
    return list(zip(np.flatnonzero(dm == 1), np.flatnonzero(dm == -1)))


def analyse(res: LeapTrialResult, rec: _Record, ctl: LeapController, seq: LeapSequence,
            near: float, far: float, nominal_speed: float) -> None:
    if len(rec.t) < 3:
        return
    t = np.array(rec.t)
    x = np.array(rec.x)
    pitch = np.array(rec.pitch)
    up = np.array(rec.up)
    lo, hi = np.array(rec.ground_lo), np.array(rec.ground_hi)
    contact = np.isfinite(lo)
    trig = [tr for tr in ctl.transitions if tr["state"] == FIRST_STEP]
    if not trig:
        res.error = res.error or "the leap never started"
        return
    t0 = trig[0]["t"]
    i0 = int(np.searchsorted(t, t0))
    res.d_j = near - rec.front[max(i0 - 1, 0)]
    knots = _knot_times(seq)
    t_td2, t_res = t0 + knots["t_touchdown2"], t0 + seq.resume_time
    flights = [(a, b) for a, b in _intervals(~contact)
               if t[b - 1] - t[a] >= MIN_FLIGHT_S - 1e-9 if b < len(t)]
    second = [(a, b) for a, b in flights if t_td2 - 0.04 <= t[a] <= t_res + 0.1]
    if not second:
        res.error = res.error or "no second-step flight"
        return
    a2, b2 = max(second, key=lambda ab: t[ab[1]] - t[ab[0]])
    res.second_flight_s = float(t[b2] - t[a2])
    first = [(a, b) for a, b in flights if t0 <= t[a] and b <= a2 and (a, b) != (a2, b2)]
    # second touch-down: start of the contact run that ends at the second lift-off
    runs = [(a, b) for a, b in _intervals(contact) if b == a2]
    td2 = runs[0][0] if runs else a2
    if first:
        a1, b1 = max(first, key=lambda ab: t[ab[1]] - t[ab[0]])
        res.first_flight_s = float(t[b1] - t[a1])
        lo1 = a1
    else:
        lo1 = td2
    # the first step begins at the trigger: tripod A's touch-down (a running robot may never
    # leave the ground between strides, so "the contact run before the flight" can be the
    # whole approach)
    res.first_step_distance = float(x[td2] - x[i0])
    res.second_step_distance = float(x[b2] - x[td2])
    res.landing_pitch_deg = math.degrees(pitch[b2])
    res.robot_takeoff = {
        "first": _state(rec, lo1 - 1), "second": _state(rec, a2 - 1)}
    before = hi[:a2][np.isfinite(hi[:a2])]
    after = lo[b2:b2 + 25][np.isfinite(lo[b2:b2 + 25])]
    res.passed_in_flight = bool(len(before) and before.max() < near and len(after)
                                and after.min() > far)
    res.landed_upright = bool(up[b2] >= UPRIGHT_LANDING and up[b2:].min() >= UPRIGHT_AFTER)
    res.cleared = bool(not res.touched_obstacle and res.passed_in_flight and res.landed_upright
                       and not res.failed)
    yaw = np.unwrap(np.array(rec.yaw))
    res.heading_change_deg = math.degrees(yaw[-1] - yaw[max(i0 - 1, 0)])
    tail = t >= t[b2] + RESUME_TIME_S - 1e-9
    if tail.any() and not res.failed:
        w = t >= t[-1] - RESUME_TIME_S
        y = np.array(rec.y)
        # along its path (the robot may land turned: heading_change_deg says how much)
        speed = math.hypot(x[w][-1] - x[w][0], y[w][-1] - y[w][0]) / (t[w][-1] - t[w][0])
        res.resumed_speed = speed
        res.resumed_running = bool(up[b2:].min() >= UPRIGHT_AFTER
                                   and speed >= RESUME_SPEED_FRACTION * nominal_speed)


def _state(rec: _Record, i: int) -> dict:
    return {"t": rec.t[i], "x": rec.x[i], "z": rec.z[i], "vx": rec.vx[i], "vz": rec.vz[i],
            "pitch_deg": math.degrees(rec.pitch[i]),
            "pitch_rate_deg_s": math.degrees(rec.rate[i])}


def _knot_times(seq: LeapSequence) -> dict:
    return seq.knots or {"t_touchdown2": 0.0}


def bench_leap(config: ExperimentConfig, leap: LeapSettings, base: Path = Path("."),
               rounds: int = 3):
    """The leap trial's closed loop (rangefinder, state machine, contact bookkeeping, every
    tick) against a bare ``mujoco.mj_step`` loop replaying its voltages on the same model:
    the :class:`hexleap.sim.bench.BenchResult` of ``hexleap sim bench`` (medians over
    ``rounds``, each round's loops one after another) and the median whole-trial wall time
    [s]."""
    from hexleap.sim.bench import result_of_rounds

    trial = LeapTrial(config, leap, base)
    sim = trial.sim
    m, d = sim.model, sim.data
    n = int(round(config.run.duration / sim.control_dt))
    snap = trial.snapshot()
    # the voltages the trial uses, recorded tick by tick outside the timing (a warm-up too)
    volts = []
    for _ in range(n):
        if not trial.advance(1):
            break
        volts.append(d.ctrl.copy())
    n_done = len(volts)
    n_phys = n_done * sim.substeps
    step, sub = mujoco.mj_step, sim.substeps
    closed, bare, c_loop, walls = [], [], [], []
    for _ in range(rounds):
        trial.restore(snap)
        t = time.perf_counter()
        trial.advance(n_done)
        walls.append(time.perf_counter() - t)
        closed.append(n_phys / walls[-1])
        trial.restore(snap)
        t = time.perf_counter()
        for v in volts:
            d.ctrl[:] = v
            for _ in range(sub):
                step(m, d)
        bare.append(n_phys / (time.perf_counter() - t))
        trial.restore(snap)
        t = time.perf_counter()
        for v in volts:
            d.ctrl[:] = v
            step(m, d, sub)
        c_loop.append(n_phys / (time.perf_counter() - t))
    return result_of_rounds(n_phys, closed, bare, c_loop), float(np.median(walls))
