"""A leap experiment's configuration: the ``[leap]`` table of an experiment TOML
(:class:`LeapSettings`) beside the robot's sections
(:class:`~hexleap.sim.config.ExperimentConfig`), and the leap sequences it names."""

from __future__ import annotations

from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any, Mapping

from hexleap.config_tables import from_table as _from_table
from hexleap.control.leap_controller import sequence_from_knots
from hexleap.errors import HexleapError
from hexleap.files import read_toml
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.planning.stride_regulator import strides_needed
from hexleap.sim.config import ExperimentConfig, config_from_dict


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




def nominal_speed(leap: LeapSettings, gait) -> float:
    """The gait's running speed by the leap's stride map: one nominal stride per half
    period [m/s]."""
    slope, offset, _, _ = leap.stride_map
    return (slope * gait.slow_angle_deg + offset) / (gait.period / 2)
