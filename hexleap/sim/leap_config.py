"""A leap experiment's configuration: the ``[leap]`` table of an experiment TOML
(:class:`LeapSettings`) beside the robot's sections
(:class:`~hexleap.sim.config.ExperimentConfig`), and the leap sequences it names. A config is
read once (:func:`read_experiment`), its ``base`` resolved (:func:`hexleap.files.read_config`)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any, Mapping

from hexleap.config_tables import check_fields, from_table, setting
from hexleap.control import leap_feedback as lf
from hexleap.control.leap_controller import (check_regulation_pairs, regulation_setting,
                                            sequence_from_knots)
from hexleap.errors import HexleapError
from hexleap.files import read_config
from hexleap.planning.leap_sequence import LeapSequence, SequenceKnots
from hexleap.sim.config import MAX_DURATION_S, ExperimentConfig, config_from_dict

SCENES = ("hurdle", "ditch")
TRIGGERS = ("range", "time", "ditch_edge")
START_DISTANCE_RANGE_M = (0.5, 20.0)
"""Start distances a leap trial may have [m]: the obstacle ahead, within the runway."""

@dataclass(frozen=True)
class LeapSettings:
    """The ``[leap]`` table of an experiment TOML."""

    scene: str = setting("hurdle", "The obstacle (hexleap.robot.scenes).", choices=SCENES)
    start_distance: float = setting(
        3.0, "Front of the robot to the obstacle's near face at the start.", unit="m",
        lo=START_DISTANCE_RANGE_M[0], hi=START_DISTANCE_RANGE_M[1])
    sequence: str | None = setting(
        None, "The leap sequence file (.json/.toml), relative to the file that names it; not "
        "set: the knots.")
    sequence_b: str | None = setting(
        None, "The sequence of leaps led by tripod B (a file, as sequence; the controller "
        "mirrors it): the running gait alternates between two touch-down states, so each "
        "lead may have its own; not set: sequence for both.")
    knots: tuple[float, ...] | None = setting(
        None, "SequenceKnots as a list of numbers (used when sequence is not set).")
    d_j: float = setting(
        0.32, "Front of the robot to the obstacle at the leap's trigger (the regulation "
        "target; with trigger = ditch_edge the design distance to the edge).", unit="m", lo=0.0, hi=2.0, lo_open=True, hi_open=True)
    d_j_b: float | None = regulation_setting("d_j_b")
    trigger: str = setting(
        "range", "range (rangefinder + stride regulation), time, or ditch_edge (the downward "
        "rangefinder sees the ditch's near edge; the leap starts at the touch-down nearest "
        "d_j before it).", choices=TRIGGERS)
    trigger_time: float = setting(
        2.0, "With trigger = time: the leap starts at tripod A's first touch-down after this.",
        unit="s", lo=0.0, hi=MAX_DURATION_S)
    p_inc: float = regulation_setting("p_inc")
    p_dec: float = regulation_setting("p_dec")
    stride_map: tuple[float, float, float, float] = setting(
        (0.00187061, 0.0448957, 0.11, 0.17), "The robot's stride map d_s = slope phi_s + "
        "offset: [slope (m/deg), offset (m), shortest and longest valid stride (m)].",
        length=4)
    spread_lead_strides: bool = regulation_setting("spread_lead_strides")
    replan_min_strides: int | None = regulation_setting("replan_min_strides")
    replan_p_inc: float | None = regulation_setting("replan_p_inc")
    replan_p_dec: float | None = regulation_setting("replan_p_dec")
    slack_strides: int = regulation_setting("slack_strides")
    near_regulation: bool = regulation_setting("near_regulation")
    learn_stride_map: bool = regulation_setting("learn_stride_map")
    learn_stride_scale: bool = regulation_setting("learn_stride_scale")
    stride_map_prior_strides: float = regulation_setting("stride_map_prior_strides")
    grippy_accel_std: float | None = regulation_setting("grippy_accel_std")
    grippy_d_j: float | None = regulation_setting("grippy_d_j")
    grippy_sequence: str | None = setting(
        None, "With grippy_accel_std: the sequence (a file, as sequence) of leaps led by "
        "either tripod on a floor read grippy (B-led leaps run it mirrored); not set: "
        "sequence and sequence_b on every floor.")
    slippery_accel_std: float | None = regulation_setting("slippery_accel_std")
    slippery_d_j: float | None = regulation_setting("slippery_d_j")
    slippery_window_s: tuple[float, float] | None = regulation_setting("slippery_window_s")
    floor_window_s: tuple[float, float] = regulation_setting("floor_window_s")
    running_height: float = setting(
        0.116, "The robot's running chassis height (the rangefinder's geometry).", unit="m",
        lo=0.0, hi=1.0, lo_open=True)
    model_design: str | None = setting(
        None, "A `hexleap plan leap --out` JSON (relative to the file that names it): its "
        "predicted take-off states go into the record beside the robot's (design_takeoff); "
        "not set: none.")
    feedback: str = setting(
        "none", "Feedback in the leap (hexleap/control/leap_feedback.py): none (the open-loop "
        "sequence), landing (the landing swing timed on the second take-off the IMU's "
        "accelerometer sees), pitch (the front / hind legs' second release shifted by the "
        "pitch the IMU measures at the second touch-down) or both; a missing or implausible "
        "measurement leaves the open-loop sequence.", choices=lf.MODES)
    feedback_apex2: tuple[float, float] | None = setting(
        None, "The nominal second flight's apex of leaps led by A and by B, as the "
        "feedback estimates it from the IMU (needed by feedback = landing, both).",
        unit="s from the trigger", lo=0.0, hi=1.0, length=2)
    feedback_pitch2: tuple[float, float] | None = setting(
        None, f"The nominal predicted take-off pitch (pitch + {lf.PITCH_HORIZON_S:g} s x "
        "pitch rate, + head "
        "down) at the detected second touch-down of leaps led by A and by B (needed by "
        "feedback = pitch, both).", unit="deg", lo=-90.0, hi=90.0, length=2)
    feedback_landing_gain: float = setting(
        lf.LANDING_GAIN, "Fraction of the predicted second touch-down's shift (twice the measured apex's) "
        "the landing swing follows (1: the legs reach the landing angle the nominal lead "
        "before the predicted touch-down).", lo=0.0, hi=2.0)
    feedback_pitch_gain: float = setting(
        lf.PITCH_GAIN, "Front legs' second release later (hind legs' earlier) by this per "
        "degree the body is more head-up at the second touch-down than feedback_pitch2, the "
        f"other way when more head-down (clipped to {lf.MAX_RELEASE_SHIFT_DEG:g} deg).",
        unit="deg/deg", lo=0.0, hi=5.0)
    sweep_starts: tuple[float, ...] | None = setting(
        None, "A sweep: one trial per start distance (with sweep_seeds, one seed each); not "
        "set: one trial from start_distance.", unit="m", lo=START_DISTANCE_RANGE_M[0],
        hi=START_DISTANCE_RANGE_M[1])
    sweep_seeds: tuple[int, ...] | None = setting(
        None, "Seeds of the sweep's trials (rangefinder noise and [run] initial_noise), one "
        "per start; not set: [run] seed for each.", lo=0)

    def __post_init__(self) -> None:
        check_fields(self, "leap")
        if self.scene == "ditch" and self.trigger == "range":
            raise HexleapError("[leap] the forward IR sensor cannot see a ditch: use trigger = "
                               "\"ditch_edge\" or \"time\"")
        if self.trigger == "ditch_edge" and self.scene != "ditch":
            raise HexleapError(f"[leap] trigger = \"ditch_edge\" needs scene = \"ditch\", got "
                               f"{self.scene!r}")
        if self.feedback in ("landing", "both") and self.feedback_apex2 is None:
            raise HexleapError(f"[leap] feedback = {self.feedback!r} needs feedback_apex2 "
                               "(the nominal second apex of A- and B-led leaps)")
        if self.feedback in ("pitch", "both") and self.feedback_pitch2 is None:
            raise HexleapError(f"[leap] feedback = {self.feedback!r} needs feedback_pitch2 "
                               "(the nominal take-off pitch of A- and B-led leaps)")
        check_regulation_pairs(self)
        if self.sweep_seeds is not None and len(self.sweep_seeds) != len(self.sweep_starts or ()):
            raise HexleapError(f"[leap] sweep_seeds has {len(self.sweep_seeds)} seeds for "
                               f"{len(self.sweep_starts or ())} sweep_starts")

    def feedback_settings(self) -> dict[str, lf.FeedbackSettings] | None:
        """The leap's feedback per lead tripod (None: the open-loop sequence)."""
        if self.feedback == "none":
            return None
        return {lead: lf.FeedbackSettings(
            self.feedback, self.feedback_apex2[i] if self.feedback_apex2 else None,
            self.feedback_pitch2[i] if self.feedback_pitch2 else None,
            self.feedback_landing_gain, self.feedback_pitch_gain)
            for i, lead in enumerate(("A", "B"))}

    def sequence_file(self, tripod: str = "A") -> str | None:
        """The sequence file of leaps led by ``tripod``: B's ``sequence_b`` where there is
        one, else ``sequence`` (None: the knots)."""
        if tripod not in ("A", "B"):
            raise HexleapError(f"tripod must be 'A' or 'B', got {tripod!r}")
        return self.sequence_b if tripod == "B" and self.sequence_b else self.sequence


def read_experiment(path: str | Path) -> tuple[ExperimentConfig, LeapSettings | None, Path]:
    """An experiment TOML, read once: (robot config, leap settings or None when it has no
    ``[leap]`` table, the folder its relative paths start from)."""
    path = Path(path)
    data = read_config(path, "config file")
    try:
        if "leap" not in data:
            return config_from_dict(data, path.parent), None, path.parent
        config, leap = leap_config_from_dict(data, path.parent)
        return config, leap, path.parent
    except HexleapError as exc:
        raise HexleapError(f"{path}: {exc}") from None


def load_leap_config(path: str | Path) -> tuple[ExperimentConfig, LeapSettings, Path]:
    """An experiment TOML with a ``[leap]`` table: (robot config, leap settings, its folder)."""
    config, leap, base = read_experiment(path)
    if leap is None:
        raise HexleapError(f"{path}: no [leap] table (not a leap experiment)")
    return config, leap, base


def leap_config_from_dict(data: Mapping[str, Any], base: Path
                          ) -> tuple[ExperimentConfig, LeapSettings]:
    """An experiment's tables (as :func:`read_experiment` reads them from a file, its base
    resolved) with a ``[leap]`` table: the robot config and the leap settings (relative paths
    from ``base``)."""
    data = dict(data)
    if "leap" not in data:
        raise HexleapError("no [leap] table (not a leap experiment)")
    table = data.pop("leap")
    leap = from_table(LeapSettings, table, "leap")
    return config_from_dict(data, Path(base), leap=True), leap


def leap_sequence(config: ExperimentConfig, leap: LeapSettings, base: Path,
                  tripod: str = "A") -> LeapSequence:
    """The sequence of leaps led by ``tripod`` (as written, led by A: the controller mirrors
    it for B). B's is ``sequence_b`` where the config names one, else A's."""
    path = leap.sequence_file(tripod)
    if path is not None:
        return LeapSequence.load(Path(base) / path)
    if not leap.knots:
        raise HexleapError("[leap] needs a sequence file or knots")
    return sequence_from_knots(SequenceKnots.from_vector(leap.knots), config.gait)


def grippy_sequence(leap: LeapSettings, base: Path) -> LeapSequence | None:
    """The sequence of leaps on a floor read grippy (``grippy_sequence``; None: not set)."""
    return LeapSequence.load(Path(base) / leap.grippy_sequence) if leap.grippy_sequence else None


def nominal_speed(leap: LeapSettings, gait) -> float:
    """The gait's running speed by the leap's stride map: one nominal stride per half
    period [m/s]."""
    slope, offset, _, _ = leap.stride_map
    return (slope * gait.slow_angle_deg + offset) / (gait.period / 2)
