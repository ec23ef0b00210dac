"""The one robot parameter set of hexleap.

Every number that describes the physical robot lives here, once, in SI units. The three-leg
model (:mod:`hexleap.model`) and the MuJoCo builder (:mod:`hexleap.robot`) both read it.

Each field's docstring (the ``doc`` metadata) names the paper's symbol and says whether the value
is the paper's or our assumption, and why. The file format (``hexleap/data/default_params.toml``)
is a public interface: sections ``[body]``, ``[leg]``, ``[motor]``, ``[ground]``, ``[running]``,
``[electronics]``; an unknown key, a wrong type or a non-physical value raises
:class:`ParameterError` naming the key.
"""

from __future__ import annotations

import tomllib
from dataclasses import MISSING, dataclass, fields, replace
from importlib import resources
from pathlib import Path
from typing import Any, Mapping

from hexleap.config_tables import check_fields, describe_values, from_table, setting
from hexleap.errors import HexleapError
from hexleap.files import read_toml

G = 9.81
"""Gravitational acceleration g, m/s^2."""


class ParameterError(HexleapError):
    """A parameter file or override is unusable; the message names the key."""


def _p(doc: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = True):
    """A required, documented float field (a config_tables :func:`setting`) with physical
    bounds: ``lo`` exclusive unless ``lo_open=False``, ``hi`` inclusive; the unit is the
    ``[unit]`` the doc gives after the symbol."""
    unit = doc[doc.index("[") + 1:doc.index("]")] if "[" in doc else ""
    return setting(MISSING, doc, unit="" if unit == "-" else unit, lo=lo, hi=hi,
                   lo_open=lo_open)


class _Section:
    """A parameter section: every field checked against its bounds when built."""

    def __post_init__(self):
        check_fields(self, _SECTION_NAMES[type(self)], ParameterError)


@dataclass(frozen=True)
class Body(_Section):
    mass: float = _p("m [kg]: total robot mass including legs. Paper, Sec. II/V: 6.2 kg.", 0.0)
    pitch_inertia: float = _p(
        "I_b [kg m^2]: body moment of inertia about the lateral axis through the COM. "
        "Paper, Sec. V (from CAD): 0.1258.", 0.0)
    hip_spacing: float = _p(
        "l_h [m]: distance between adjacent hips along the body (hind-middle = middle-front). "
        "Ours, not given by the paper: fitted to its reported numbers (docs/calibration.md) "
        "within 0.15-0.20 m, what fits a 0.47 m body with 0.13 m legs.", 0.0, 0.3)
    com_ahead_of_mid_hip: float = _p(
        "l_c [m]: COM ahead of the middle hip along the body axis. Ours: the paper (Fig. 1b) "
        "says only 'slightly toward the front'; fitted within 0-0.04 m.", -0.1, 0.1,
        lo_open=False)
    com_below_hips: float = _p(
        "h_c [m]: COM below the line through the hips (body frame; negative = above). "
        "Ours: fitted within +-0.02 m.", -0.05, 0.05, lo_open=False)
    length: float = _p("Body shell length [m]. Paper, Sec. V: 0.47.", 0.0)
    width: float = _p("Body shell width [m]. Paper, Sec. V: 0.37.", 0.0)
    thickness: float = _p(
        "Body shell thickness [m]. Derived from the paper: standing height 0.14 m minus "
        "ground clearance 0.082 m = 0.058 m; the shell is centred on the COM (ours).", 0.0)


@dataclass(frozen=True)
class Leg(_Section):
    radius: float = _p("r_w [m]: radius of the half-circular leg. Paper: diameter 0.13 m.", 0.0)
    hip_offset: float = _p(
        "r_s [m]: how far the hip axis sits inside the rim, on the diameter through the leg's "
        "top; the hip is r_w - r_s from the rim's centre. Ours: the hip near the end of the "
        "half circle as on RHex-class legs; fitted within 0-0.02 m.", 0.0, None,
        lo_open=False)
    spring_angle_deg: float = _p(
        "xi_t [deg]: position of the torsion spring (the R-SLIP leg's pivot), an angle "
        "below the top of the leg's circle, on its front side, ahead of the hip (why: "
        "docs/three_leg_model.md). Paper, Sec. V: 35 (35-65 admissible).", 0.0, 90.0)
    spring_stiffness: float = _p(
        "K_t [N m/rad]: torsion-spring stiffness of one real leg. Ours (the paper's Fig. 9 "
        "data are not tabulated): fitted within 2-30 N m/rad, a polyethylene half circle "
        "from 3 cm to 1 mm of static sag under m g / 3.", 0.0)
    mass: float = _p(
        "Mass of one leg [kg] (polyethylene + tread). Paper, Sec. V: 0.068. The MuJoCo "
        "robot uses it; the three-leg model's physical mode takes the leg's inertia about "
        "the hip from it (hexleap.model.motor.leg_inertia_about_hip), its paper mode treats "
        "legs as massless.", 0.0)
    width: float = _p("Lateral width of a leg's tread [m]. Ours (RHex-class tread).", 0.0)
    rim_thickness: float = _p(
        "Radial thickness of the leg's polyethylene strip [m]. Ours (RHex-class leg).", 0.0)


@dataclass(frozen=True)
class Motor(_Section):
    voltage: float = _p("V_s [V]: supply voltage, the largest |V_i| of eq. (8). Ours: 24 V.", 0.0)
    back_emf_constant: float = _p(
        "k_b [V s/rad]: motor back-EMF constant. Ours: Maxon RE 30 24 V graphite-brush "
        "(60 W) class datasheet, 0.0259 (equals k_t in SI).", 0.0)
    torque_constant: float = _p(
        "k_t [N m/A]: motor torque constant. Ours: RE 30 24 V class, 25.9 mN m/A.", 0.0)
    gear_ratio: float = _p(
        "N_g [-]: gearhead ratio. Ours: a GP 32 class catalogue ratio (14, 18, 23, 33, 51), "
        "chosen by the calibration.", 0.0)
    gear_efficiency: float = _p("E_g [-]: gearhead efficiency. Ours: 0.75 (two-stage).", 0.0, 1.0)
    resistance: float = _p(
        "R [ohm]: motor terminal resistance. Ours: RE 30 24 V class datasheet, 0.611 ohm "
        "(peak power V^2/4R E_g = 177 W per motor; motor mass 0.238 kg).", 0.0)
    rotor_inertia: float = _p(
        "J_r [kg m^2]: rotor plus gearhead inertia at the motor shaft; the leg feels "
        "J_r N_g^2 (MuJoCo joint armature; the model's physical mode). Ours: RE 30 class "
        "datasheet, 33.5 g cm^2 rotor + ~1 g cm^2 gearhead. The paper's eq. (8) omits it.",
        0.0, lo_open=False)
    current_limit: float = _p(
        "I_max [A]: the motor driver's current limit, |i| <= I_max, so |tau| <= k_t N_g E_g "
        "I_max at the output (hexleap.model.motor). Ours: a 15 A-peak servo amplifier class "
        "(ESCON 50/5). The paper's eq. (8) has no limit (the model's paper mode).", 0.0)


@dataclass(frozen=True)
class Ground(_Section):
    friction: float = _p(
        "mu [-]: leg-ground Coulomb friction coefficient (rubber tread on a hard floor). Ours.",
        0.0, 3.0)


@dataclass(frozen=True)
class Running(_Section):
    forward_speed: float = _p(
        "dX_c0 [m/s]: forward COM speed at touch-down when a leap starts from running. Ours: "
        "fitted within 0.6-2 m/s, what a RHex-class robot runs at.", 0.0, 5.0, lo_open=False)
    vertical_speed: float = _p(
        "dZ_c0 [m/s]: vertical COM speed at touch-down (negative = falling). Ours: fitted "
        "within -0.6-0 m/s (landing from a running flight phase).", -3.0, 3.0)
    touchdown_height: float = _p(
        "Z_c0 [m]: COM height at touch-down from running, where the first step of a leap "
        "starts (level body). Ours: the paper's Fig. 3 varies it; the leap's design choice.",
        0.0, 0.3)


@dataclass(frozen=True)
class Electronics(_Section):
    control_rate: float = _p("Control loop rate [Hz]. Paper, Sec. V: 500 Hz (sbRIO-9602).", 0.0)


@dataclass(frozen=True)
class RobotParams:
    """The whole robot: one frozen, validated value. Load with :func:`load_params`."""

    body: Body
    leg: Leg
    motor: Motor
    ground: Ground
    running: Running
    electronics: Electronics

    # --- derived quantities (computed, never stored twice) -----------------------------
    @property
    def hip_to_centre(self) -> float:
        """r_w - r_s [m]: distance from the hip axis to the centre of the leg's circle."""
        return self.leg.radius - self.leg.hip_offset

    @property
    def motor_torque_gain(self) -> float:
        """k_t N_g E_g / R [N m/V]: output torque per volt at zero speed, eq. (8)."""
        m = self.motor
        return m.torque_constant * m.gear_ratio * m.gear_efficiency / m.resistance

    @property
    def motor_damping(self) -> float:
        """k_b k_t N_g^2 E_g / R [N m s/rad]: back-EMF torque per unit output speed, eq. (8)."""
        return self.motor_torque_gain * self.motor.back_emf_constant * self.motor.gear_ratio

    @property
    def stall_torque(self) -> float:
        """Output torque at zero speed and full supply voltage [N m]."""
        return self.motor_torque_gain * self.motor.voltage

    @property
    def no_load_speed(self) -> float:
        """Output shaft speed at full voltage and zero torque [rad/s]."""
        return self.motor.voltage / (self.motor.back_emf_constant * self.motor.gear_ratio)

    def on_floor(self, friction: float) -> "RobotParams":
        """A copy on a floor of this ``[ground] friction`` (mu)."""
        return replace(self, ground=replace(self.ground, friction=float(friction)))

    def with_overrides(self, overrides: Mapping[str, Mapping[str, Any]]) -> "RobotParams":
        """A copy with ``{section: {key: value}}`` applied and validated."""
        sections = {f.name: getattr(self, f.name) for f in fields(self)}
        for sec, values in overrides.items():
            if sec not in sections:
                raise ParameterError(f"unknown section [{sec}]; known: {', '.join(sections)}")
            if not isinstance(values, Mapping):
                raise ParameterError(f"[{sec}] must be a table of key = value")
            sections[sec] = _build_section(type(sections[sec]), sec, values, base=sections[sec])
        out = RobotParams(**sections)
        _check_consistency(out)
        return out

    def to_dict(self) -> dict[str, dict[str, float]]:
        return {f.name: {g.name: getattr(getattr(self, f.name), g.name)
                         for g in fields(getattr(self, f.name))} for f in fields(self)}


_SECTION_TYPES = {"body": Body, "leg": Leg, "motor": Motor, "ground": Ground,
                  "running": Running, "electronics": Electronics}
_SECTION_NAMES = {cls: sec for sec, cls in _SECTION_TYPES.items()}


def _build_section(cls, sec: str, values: Mapping[str, Any], base=None):
    return from_table(cls, values, sec, base=base, error=ParameterError)


def _check_consistency(p: RobotParams) -> None:
    """Cross-field checks: geometry that no real robot of this kind could have."""
    if p.leg.hip_offset >= p.leg.radius:
        raise ParameterError(
            f"[leg] hip_offset = {p.leg.hip_offset} must be < [leg] radius = {p.leg.radius}: "
            "the hip would sit at or below the leg's centre, too high above the rim for the "
            "leg to hold it off the ground")
    if p.body.hip_spacing < 2 * p.leg.radius:
        raise ParameterError(
            f"[body] hip_spacing = {p.body.hip_spacing} is less than a leg diameter "
            f"({2 * p.leg.radius}): adjacent legs on one side would collide")
    reach = p.leg.radius + p.hip_to_centre  # highest hip height, leg straight down
    if p.body.thickness / 2 >= reach:
        raise ParameterError(
            f"[body] thickness = {p.body.thickness}: the body's underside would be below "
            f"the ground with the legs at full reach ({reach:.3f} m)")
    if p.leg.mass * 6 >= p.body.mass:
        raise ParameterError(
            f"[leg] mass = {p.leg.mass}: six legs outweigh [body] mass = {p.body.mass}")


DEFAULT_PARAMS_FILE = "default_params.toml"


def params_from_dict(data: Mapping[str, Any], *, base: RobotParams | None = None) -> RobotParams:
    """Build and validate from ``{section: {key: value}}``; missing keys come from ``base``."""
    for sec in data:
        if sec not in _SECTION_TYPES:
            raise ParameterError(
                f"unknown section [{sec}]; known: {', '.join(_SECTION_TYPES)}")
    if base is not None:
        return base.with_overrides(data)
    sections = {}
    for sec, cls in _SECTION_TYPES.items():
        values = data.get(sec)
        if values is None:
            raise ParameterError(f"missing section [{sec}]")
        if not isinstance(values, Mapping):
            raise ParameterError(f"[{sec}] must be a table of key = value")
        sections[sec] = _build_section(cls, sec, values)
    out = RobotParams(**sections)
    _check_consistency(out)
    return out


def default_params() -> RobotParams:
    """The package default parameter set (``hexleap/data/default_params.toml``)."""
    text = resources.files("hexleap.data").joinpath(DEFAULT_PARAMS_FILE).read_text()
    return params_from_dict(tomllib.loads(text))


def load_params(path: str | Path | None = None) -> RobotParams:
    """Load a parameter file. A partial file overrides the package default key by key."""
    if path is None:
        return default_params()
    path = Path(path)
    data = read_toml(path, "parameter file", ParameterError)
    try:
        return params_from_dict(data, base=default_params())
    except ParameterError as exc:
        raise ParameterError(f"{path}: {exc}") from None


def describe(p: RobotParams) -> str:
    """Every parameter of ``p`` with its unit, bounds and documentation (symbol and source),
    read from the fields' config_tables settings: the same metadata that checks a file."""
    head = (f"  {'key':<22}   {'value':<12} {'unit':<10} {'allowed':<16} "
            "symbol [unit]: meaning; source")
    return "\n".join([head] + [describe_values(getattr(p, f.name), f.name) for f in fields(p)])


__all__ = ["RobotParams", "Body", "Leg", "Motor", "Ground", "Running", "Electronics",
           "ParameterError", "load_params", "default_params", "params_from_dict", "describe",
           "G", "replace"]


def params_toml(p: "RobotParams", header: str) -> str:
    """A complete parameter file for ``p`` (loadable with ``--params``)."""
    lines = [f"# {ln}" if ln else "#" for ln in header.splitlines()]
    for sec, values in p.to_dict().items():
        lines.append(f"\n[{sec}]")
        lines += [f"{k} = {v!r}" for k, v in values.items()]
    return "\n".join(lines) + "\n"
