"""The leap as a timing-based motion sequence: per leg, the hip reference against time.

The paper's robot had no feedback fast enough for a 70 ms stance, so its leap is open loop
from the trigger (tripod A's touch-down in the stride the leap starts in). A
:class:`LeapSequence` is that plan as plain data: one row of six hip angles [rad] per control
tick (500 Hz) from the trigger, the legs named in the file. Angles are absolute hip angles
(0 = leg straight down, positive = the running direction) known modulo one turn: when the
sequence starts, each leg's column is shifted by a whole number of turns to the turn nearest
to where that leg is (:meth:`LeapSequence.unwrapped_to`).

:class:`SequenceKnots` is the few numbers a designer (the model planner, or an optimiser on the
robot) chooses; :meth:`SequenceKnots.to_sequence` turns them into the 500 Hz table. The table,
not the knots, is what runs: a sequence from anywhere else (hand-made, recorded) replays the
same way. Save and load as JSON (``.json``) or TOML (``.toml``).

Nothing here imports MuJoCo or the simulator.
"""

from __future__ import annotations

import json
import math
import tomllib
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path

import numpy as np

from hexleap.errors import HexleapError
from hexleap.files import check_output_file, write_text

TWO_PI = 2.0 * math.pi
LEG_NAMES = ("front_left", "middle_left", "hind_left", "front_right", "middle_right", "hind_right")
"""Column order (the robot's LEGS order, restated so that planning never loads the robot)."""
TRIPOD_A = ("front_left", "middle_right", "hind_left")
TRIPOD_B = ("front_right", "middle_left", "hind_right")
PAIRS = ("front", "middle", "hind")
"""The leg pairs (left and right) from the front."""
MIN_RECIRCULATION_RAD = 0.5
"""A recirculating leg's next target is at least this far ahead [rad]: it goes round over
the top, never backward through the ground."""
NODE_SNAP = 1e-6
"""A read this close before a table node [in ticks] is read at the node. The robot's
controller reads at its accumulated clock, a hair after each node; the sagittal model reads at
tick x dt less the robot's trigger time, which rounding can put a hair before it, where the
piecewise-constant speed is the previous segment's: the PD law's damping term a tick late."""

SAVED_DECIMALS = 6
"""Hip angles are saved to this many decimals [rad] (1e-6 rad: far below any motor's reach)."""


def _saved_angles(q) -> list[list[float]]:
    return [[round(float(v), SAVED_DECIMALS) for v in row] for row in q]


@dataclass
class LeapSequence:
    """Hip references against time from the trigger. ``q`` is (n, 6) [rad], ``rate`` [Hz]."""

    q: np.ndarray
    rate: float = 500.0
    legs: tuple[str, ...] = LEG_NAMES
    resume_time: float = 0.0
    """Time [s] from the trigger at which the Buehler clock takes over again (0: at the end)."""
    note: str = ""
    knots: dict = field(default_factory=dict)
    """The :class:`SequenceKnots` it was made from, if any (phase times for the log)."""

    def __post_init__(self) -> None:
        self.q = np.asarray(self.q, dtype=float)
        if self.q.ndim != 2 or self.q.shape[1] != len(self.legs) or len(self.q) < 2:
            raise HexleapError(f"a leap sequence needs (n >= 2, {len(self.legs)}) angles, got "
                               f"shape {self.q.shape}")
        if not np.isfinite(self.q).all():
            raise HexleapError("a leap sequence has non-finite angles")
        if not (self.rate > 0 and math.isfinite(self.rate)):
            raise HexleapError(f"sequence rate {self.rate!r} Hz must be positive")
        self.legs = tuple(self.legs)
        if sorted(self.legs) != sorted(LEG_NAMES):
            raise HexleapError(f"sequence legs {self.legs} are not the robot's six legs")
        if not self.resume_time:
            self.resume_time = self.duration

    @property
    def duration(self) -> float:
        return (len(self.q) - 1) / self.rate

    @property
    def t(self) -> np.ndarray:
        return np.arange(len(self.q)) / self.rate

    def in_order(self, legs=LEG_NAMES) -> "LeapSequence":
        """The same sequence with its columns in ``legs`` order."""
        idx = [self.legs.index(leg) for leg in legs]
        return LeapSequence(self.q[:, idx], self.rate, tuple(legs), self.resume_time, self.note,
                            self.knots)

    def mirrored(self) -> "LeapSequence":
        """Tripods swapped (left and right legs exchange columns): the same leap led by
        tripod B. The robot is mirror-symmetric, so the mirrored leap is the same motion."""
        swap = {leg: (leg.replace("left", "right") if "left" in leg
                      else leg.replace("right", "left")) for leg in self.legs}
        idx = [self.legs.index(swap[leg]) for leg in self.legs]
        return LeapSequence(self.q[:, idx], self.rate, self.legs, self.resume_time, self.note,
                            self.knots)

    def unwrapped_to(self, q_now: np.ndarray) -> np.ndarray:
        """(n, 6) angles, each column shifted by whole turns so row 0 is nearest ``q_now``."""
        k = np.round((np.asarray(q_now) - self.q[0]) / TWO_PI)
        return self.q + TWO_PI * k

    def reference(self, t: float, q: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """(angle, speed) at time ``t`` [s] from the trigger, linear between ticks."""
        q = self.q if q is None else q
        x = t * self.rate
        node = round(x)
        if 0.0 < node - x < NODE_SNAP:
            x = float(node)  # a read a rounding error before a tick is that tick's
        x = min(max(x, 0.0), len(q) - 1.000001)
        i = int(x)
        f = x - i
        w = (q[i + 1] - q[i]) * self.rate
        return q[i] + f * (q[i + 1] - q[i]), w

    # -- files ------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {"rate": self.rate, "legs": list(self.legs), "resume_time": self.resume_time,
                "note": self.note, "knots": self.knots, "q": _saved_angles(self.q)}

    @classmethod
    def from_dict(cls, d: dict) -> "LeapSequence":
        """The sequence :meth:`to_dict` gave (raises KeyError, ValueError, TypeError on a
        dict that is not one)."""
        return cls(np.array(d["q"], dtype=float), float(d.get("rate", 500.0)),
                   tuple(d.get("legs", LEG_NAMES)), float(d.get("resume_time", 0.0)),
                   str(d.get("note", "")), dict(d.get("knots", {})))

    def as_saved(self) -> "LeapSequence":
        """This sequence as a file will give it back (angles to :data:`SAVED_DECIMALS`): a
        leap is chaotic enough that a 5e-7 rad rounding moves its flight by a tick, so what
        is optimised is what is saved."""
        return LeapSequence(np.array(_saved_angles(self.q)), self.rate, self.legs,
                            self.resume_time, self.note, dict(self.knots))

    @staticmethod
    def check_path(path: str | Path, what: str = "sequence file") -> Path:
        """Say now, before any work, if a sequence cannot be saved at ``path``: a ``.json``
        or ``.toml`` file that can be written."""
        path = Path(path)
        if path.suffix not in (".json", ".toml"):
            raise HexleapError(f"{what} {path} must end in .json or .toml (a sequence file)")
        return check_output_file(path, what)

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        d = self.to_dict()
        if path.suffix == ".json":
            text = json.dumps(d) + "\n"
        elif path.suffix == ".toml":
            rows = ",\n".join("  [" + ", ".join(f"{v:.6f}" for v in row) + "]" for row in self.q)
            text = (
                f"# hexleap leap sequence: hip angle [rad] per leg per tick from the trigger\n"
                f"rate = {self.rate!r}\nresume_time = {self.resume_time!r}\n"
                f"note = {json.dumps(self.note)}\nlegs = {json.dumps(list(self.legs))}\n"
                + "".join(f"knots.{k} = {float(v)!r}\n" for k, v in self.knots.items()) +
                f"q = [\n{rows}\n]\n")
        else:
            raise HexleapError(f"sequence file {path} must end in .json or .toml")
        return write_text(path, text, "sequence file")

    @classmethod
    def load(cls, path: str | Path) -> "LeapSequence":
        """The sequence in ``path`` (.json, else TOML); a one-line :class:`HexleapError`
        naming the file when it is missing, a directory, unreadable, empty, not UTF-8, not
        valid JSON/TOML or not a leap sequence."""
        path = Path(path)
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            raise HexleapError(f"sequence file not found: {path}") from None
        except IsADirectoryError:
            raise HexleapError(f"sequence file {path} is a directory, not a file") from None
        except OSError as exc:
            raise HexleapError(f"cannot read sequence file {path}: "
                               f"{exc.strerror or exc}") from None
        if not data.strip():
            raise HexleapError(f"sequence file {path} is empty")
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as exc:
            raise HexleapError(f"sequence file {path} is not UTF-8 text (byte "
                               f"{data[exc.start]:#04x} at offset {exc.start})") from None
        kind = "JSON" if path.suffix == ".json" else "TOML"
        try:
            d = json.loads(text) if kind == "JSON" else tomllib.loads(text)
        except (ValueError, RecursionError) as exc:  # JSONDecodeError, TOMLDecodeError
            raise HexleapError(f"sequence file {path} is not valid {kind}: "
                               f"{str(exc).splitlines()[0] if str(exc) else type(exc).__name__}"
                               ) from None
        if not isinstance(d, dict) or "q" not in d:
            raise HexleapError(f"sequence file {path} is not a leap sequence: no 'q' (the "
                               "hip angles per tick)")
        try:
            return cls.from_dict(d)
        except (KeyError, ValueError, TypeError, OverflowError) as exc:
            raise HexleapError(f"sequence file {path} is not a leap sequence: {exc}") from None


@dataclass(frozen=True)
class SequenceKnots:
    """The designer's numbers; times [s] from the trigger, angles [deg] (0 = leg down).

    The trigger is tripod A's touch-down: A is at the clock's touch-down angle, B has just
    left the ground. First step: A thrusts to ``a_release1`` by ``t_release1`` and then
    recirculates over the top; B recirculates at once. Both reach ``touchdown2`` at
    ``t_touchdown2`` (all six legs together: the synchronisation) and thrust to
    ``release2`` by ``t_release2``. Then they recirculate to the running gait: tripod A
    reaches the clock's touch-down angle at ``t_resume``, when the clock takes over again
    with B half a period behind.
    """

    a_release1: float = 45.0
    t_release1: float = 0.06
    touchdown2: float = -35.0
    t_touchdown2: float = 0.20
    release2: float = 60.0
    t_release2: float = 0.28
    t_resume: float = 0.45
    b_start: float = 0.0
    """When tripod B starts its recirculation [s] (0: at the trigger)."""
    land_backward: float = 0.0
    """After the second release, legs that swing back under the body to their landing angle
    instead of on over the top. Their reaction on the body then pitches it head-down in the
    flight, against the head-up rotation the thrust leaves (the paper's Fig. 3 torque
    effect), where a forward swing adds to it. With a six-leg landing (``t_land`` > 0) the
    number of leg pairs, from the front, that swing back (0-3, rounded; the others go over
    the top: a hind leg swinging down under the body over the obstacle would strike it);
    without, >= 0.5 sends both tripods back. 0: all over the top."""
    hold2: float = 0.0
    """The legs hold their second release angle this long [s] before they swing to the
    landing (a backward swing waits until the body is past the obstacle)."""
    release2_front: float = 0.0
    """Front legs' second release angle relative to ``release2`` [deg]: a front leg that
    stops thrusting earlier lifts the nose less (paper: front legs leave first)."""
    release2_hind: float = 0.0
    """Hind legs' second release angle relative to ``release2`` [deg]: a hind leg that
    thrusts on pushes the tail up, against the head-up rotation of the thrust."""
    t_land: float = 0.0
    """> 0: a six-leg landing. After the second release all six legs swing together (left
    and right alike) to ``land_angle``, reached at ``t_land`` [s], and hold it through the
    touch-down; only then do the tripods part for the resume (A a whole turn round, B on
    in its stance). A tripod has two legs on one side, so tripods that move differently in
    the flight (each to its own resume angle) exchange yaw and roll momentum with the body
    through their offset masses, and land on one side first; legs moving alike cannot.
    0: each tripod swings straight to its resume angle (the earlier behaviour)."""
    land_angle: float = -40.0
    """All six legs' hip angle for the six-leg landing [deg] (with ``t_land`` > 0)."""
    land_stagger: float = 0.0
    """Six-leg landing: the middle legs start and end their swing to ``land_angle`` this much
    later than the front legs, the hind legs twice as much [s] (left and right alike, so no
    yaw or roll is exchanged). With ``land_backward`` each pair swings back under the body
    once its hips are past the obstacle; 0: all six swing together."""

    def vector(self) -> np.ndarray:
        return np.array([getattr(self, f.name) for f in fields(self)])

    @classmethod
    def from_vector(cls, v) -> "SequenceKnots":
        return cls(*[float(x) for x in v])

    def check(self) -> None:
        ts = (0.0, self.t_release1, self.t_touchdown2, self.t_release2, self.t_resume)
        if not all(b > a for a, b in zip(ts, ts[1:])) or not 0 <= self.b_start < self.t_touchdown2:
            raise HexleapError(f"sequence times must increase: {ts}, B from {self.b_start}")
        if self.t_land and not self.t_release2 + self.hold2 < self.t_land < self.t_resume:
            raise HexleapError(f"t_land = {self.t_land} s must lie between the second release "
                               f"(+ hold) and the resume ({self.t_release2 + self.hold2}, "
                               f"{self.t_resume})")
        if not 0 <= self.land_backward <= 3:
            raise HexleapError(f"land_backward = {self.land_backward} must be 0-3 (leg pairs "
                               f"that swing back under the body)")
        if self.land_stagger < 0 or (self.land_stagger and not self.t_land):
            raise HexleapError(f"land_stagger = {self.land_stagger} s must be >= 0 and needs "
                               f"a six-leg landing (t_land > 0)")
        if self.t_land and not self.t_land + 2 * self.land_stagger < self.t_resume:
            raise HexleapError(f"the hind legs' landing swing ends at t_land + 2 land_stagger "
                               f"= {self.t_land + 2 * self.land_stagger:.3f} s, not before the "
                               f"resume ({self.t_resume} s)")

    def to_sequence(self, a_td: float, b_now: float, b_speed: float, resume_a: float,
                    resume_b: float, rate: float = 500.0) -> LeapSequence:
        """The 500 Hz table. ``a_td``: tripod A's angle at the trigger [rad] (its touch-down
        angle); ``b_now``, ``b_speed``: tripod B's reference angle [rad] and speed [rad/s]
        then; ``resume_a``, ``resume_b``: the resumed clock's angles at ``t_resume`` (modulo
        a turn)."""
        self.check()
        r = math.radians

        def ahead(target: float, after: float, min_gap: float = 0.0) -> float:
            """``target`` shifted by whole turns to the first value >= after + min_gap."""
            return target + TWO_PI * math.ceil((after + min_gap - target) / TWO_PI)

        def behind(target: float, before: float, min_gap: float = 0.0) -> float:
            """``target`` shifted by whole turns to the last value <= before - min_gap."""
            return target + TWO_PI * math.floor((before - min_gap - target) / TWO_PI)

        a_rel1 = ahead(r(self.a_release1), a_td)
        td2_a = ahead(r(self.touchdown2), a_rel1, MIN_RECIRCULATION_RAD)
        b_at_start = b_now + b_speed * self.b_start
        td2_b = ahead(r(self.touchdown2), b_at_start, MIN_RECIRCULATION_RAD)
        thrust = r(self.release2) - r(self.touchdown2)
        rel2_a, rel2_b = td2_a + thrust, td2_b + thrust
        t_hold = self.t_release2 + max(0.0, min(self.hold2, self.t_resume - self.t_release2
                                                - 0.02))
        land_a: list[tuple[float, float]] = []
        land_b: list[tuple[float, float]] = []
        delta = {"front": r(self.release2_front), "middle": 0.0, "hind": r(self.release2_hind)}
        if self.t_land > 0:
            # both tripods to the same landing angle (they are a whole number of turns apart),
            # held to t_land; then A goes a whole turn round to resume_a, B on to resume_b
            # (the legs that swing back land and resume whole turns lower: in the loop below)
            la = ahead(r(self.land_angle), rel2_a, MIN_RECIRCULATION_RAD)
            lb = la + (td2_b - td2_a)
            land_a, land_b = [(self.t_land, la)], [(self.t_land, lb)]
            a_res = ahead(resume_a, la, MIN_RECIRCULATION_RAD + math.pi)
            b_res = ahead(resume_b, lb, 0.0)
        elif self.land_backward >= 0.5:
            a_res = behind(resume_a, rel2_a, MIN_RECIRCULATION_RAD)
            b_res = behind(resume_b, rel2_b, MIN_RECIRCULATION_RAD)
        else:
            a_res = ahead(resume_a, rel2_a, MIN_RECIRCULATION_RAD)
            b_res = ahead(resume_b, rel2_b, MIN_RECIRCULATION_RAD)
        ka = [(0.0, a_td), (self.t_release1, a_rel1), (self.t_touchdown2, td2_a),
              (self.t_release2, rel2_a), (t_hold, rel2_a), *land_a, (self.t_resume, a_res)]
        kb = [(0.0, b_now)]
        if self.b_start > 0:
            kb.append((self.b_start, b_at_start))
        kb += [(self.t_touchdown2, td2_b), (self.t_release2, rel2_b), (t_hold, rel2_b),
               *land_b, (self.t_resume, b_res)]
        n = int(round(self.t_resume * rate)) + 1
        t = np.arange(n) / rate
        q = np.zeros((n, len(LEG_NAMES)))
        for j, leg in enumerate(LEG_NAMES):
            knots = list(ka if leg in TRIPOD_A else kb)
            i = [k for k, (tk, _) in enumerate(knots) if tk == self.t_release2][0]
            group = leg.split("_")[0]
            dq = delta[group]
            knots[i] = (knots[i][0], knots[i][1] + dq)  # this leg's own release
            if i + 1 < len(knots) and knots[i + 1][0] == t_hold and t_hold > self.t_release2:
                knots[i + 1] = (knots[i + 1][0], knots[i + 1][1] + dq)
            if self.t_land > 0 and PAIRS.index(group) < round(self.land_backward):
                # back under the body from this leg's own release: land and resume k turns lower
                back = behind(r(self.land_angle), knots[i][1], MIN_RECIRCULATION_RAD)
                turns = knots[i + 2][1] - back
                knots[i + 2] = (knots[i + 2][0], back)
                knots[i + 3] = (knots[i + 3][0], knots[i + 3][1] - turns)
            if self.land_stagger:
                # this pair's hold end and landing arrival, later by its place along the body
                lag = PAIRS.index(group) * self.land_stagger
                knots[i + 1] = (t_hold + lag, knots[i][1])
                knots[i + 2] = (self.t_land + lag, knots[i + 2][1])
            q[:, j] = np.interp(t, *zip(*knots))
        return LeapSequence(q, rate, LEG_NAMES, self.t_resume,
                            knots={k: float(v) for k, v in asdict(self).items()})


def nominal_tripod_angles(period: float, slow_duration: float, slow_angle_deg: float,
                          offset_deg: float) -> tuple[float, float, float]:
    """At a tripod's touch-down in steady Buehler-clock running: (that tripod's angle, the
    other tripod's angle, its speed) [rad, rad/s]. The other tripod touched down half a period
    earlier at the same angle (mod 2 pi): it is still in its slow swing when the slow swing is
    longer than half a period (the stances overlap), else in its fast swing. The same
    arithmetic as :class:`hexleap.control.buehler_clock.BuehlerClock` (tested against it)."""
    phi = math.radians(slow_angle_deg)
    a0 = math.radians(offset_deg) - phi / 2
    since = period / 2  # since the other tripod's touch-down
    if since < slow_duration:
        w = phi / slow_duration
        return a0, a0 - TWO_PI + w * since, w
    w = (TWO_PI - phi) / (period - slow_duration)
    return a0, a0 + phi - TWO_PI + w * (since - slow_duration), w


def sequence_for_gait(knots: SequenceKnots, period: float, slow_duration: float,
                      slow_angle_deg: float, offset_deg: float, rate: float = 500.0) -> LeapSequence:
    """The 500 Hz table of ``knots`` for a leap led by tripod A from steady running on this
    gait; the running clock resumes with A touching down at ``t_resume``."""
    a_td, b_now, b_speed = nominal_tripod_angles(period, slow_duration, slow_angle_deg,
                                                 offset_deg)
    return knots.to_sequence(a_td, b_now, b_speed, a_td, b_now, rate)
