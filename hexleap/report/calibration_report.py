"""The calibration report (``hexleap model calibrate``): Markdown, PNG and the fitted parameter
file."""

from __future__ import annotations

from pathlib import Path

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from hexleap.files import output_dir, save_figure, write_text
from hexleap.model.calibration.fit import CalibrationResult
from hexleap.model.calibration.protocol import OBSERVABLES
from hexleap.model.energy_budget import energy_budget
from hexleap.model.motor import leg_inertia_about_hip, reflected_rotor_inertia, torque_limit
from hexleap.params import params_toml

REPORT_FILES = ("calibration.png", "calibration.md", "calibrated_params.toml")
"""What :func:`write_report` writes in its directory."""


def check_report_dir(out: str | Path) -> Path:
    """Create ``out`` and check that the report's files can be written there; call it before
    the fit (which takes minutes), so that a bad ``--out`` costs none of it."""
    return output_dir(out, REPORT_FILES)


def write_report(res: CalibrationResult, out: str | Path, sens: np.ndarray | None = None,
                 config_name: str = "calibration") -> dict[str, Path]:
    """Markdown report, PNG figure and the fitted parameter file in ``out``."""
    out = check_report_dir(out)
    cfg = res.config
    names = cfg.names
    on_bound = res.on_bound()
    md = [f"# Calibration of the three-leg model ({config_name})", "",
          f"Cost (sum of squared weighted residuals): **{res.cost:.3f}** after "
          f"{res.evaluations} model evaluations (each one runs the whole two-step protocol).",
          "", "## Targets", "",
          "| target | kind (scale) | weight | paper | achieved | misfit [scales] | met |",
          "|---|---|---|---|---|---|---|"]
    for t, r in zip(cfg.targets, res.residuals):
        a = res.observed[t.name]
        sym = {"equal": "=", "at_least": ">=", "at_most": "<="}[t.kind]
        d = r / t.weight if t.weight else 0.0
        met = "yes" if abs(d) <= 1 else "no"
        md.append(f"| {t.name} | {sym} (±{t.scale:g}) | {t.weight:g} | {t.value:g} | "
                  f"{a:.4g} | {d:+.2f} | {met} |")
    md += ["", "Misfit = (achieved - target) / scale (zero for a one-sided target that is met); "
           "the cost sums (weight x misfit)^2. A target is met within one scale. "
           "Observables: " + "; ".join(f"`{k}`: {v}" for k, v in OBSERVABLES.items()
                                        if k in {t.name for t in cfg.targets}) + ".", "",
           "## Fitted parameters", "", "| parameter | lower | upper | fitted | on a bound |",
           "|---|---|---|---|---|"]
    for (name, (lo, hi)), v in zip(cfg.free.items(), res.x):
        b = next((s for s in on_bound if s.startswith(name + " ")), "")
        md.append(f"| {name} | {lo:g} | {hi:g} | {v:.5g} | {b.split(' ')[-1] if b else ''} |")
    for dst, src in cfg.tied.items():
        md.append(f"| {dst} | | | = {src} | |")
    p = res.params
    first = energy_budget(p, step_distance=0.43, rise=0.1, stance_time=0.08, motors=3)
    vx1 = p.running.forward_speed + max(0.0, res.observed.get("first_speedup", 0.0) or 0.0)
    second = energy_budget(p, step_distance=0.74, rise=0.1, stance_time=0.067, motors=6,
                           run_in_speed=vx1)
    m = p.motor
    md += ["", "## Motor", "",
           f"Class: Maxon RE 30, 24 V graphite-brush (60 W) with a GP 32 class gearhead "
           f"(0.238 kg each; six: 1.43 kg of the 6.2 kg robot). R = {m.resistance:g} ohm, "
           f"k_t = k_b = {m.torque_constant:g} N m/A, rotor + gearhead "
           f"{m.rotor_inertia * 1e7:.1f} g cm^2, gear ratio {m.gear_ratio:g} (E_g "
           f"{m.gear_efficiency:g}), driver limit {m.current_limit:g} A. "
           f"Peak power V^2/(4R) E_g = {m.voltage ** 2 / (4 * m.resistance) * m.gear_efficiency:.0f} W; "
           f"stall torque (unlimited) {p.stall_torque:.1f} N m, at the current limit "
           f"{torque_limit(p):.1f} N m; no-load speed {p.no_load_speed:.1f} rad/s. "
           f"The leg feels {reflected_rotor_inertia(p) * 1e4:.1f}e-4 kg m^2 of rotor "
           f"(N_g^2 J_r) and {leg_inertia_about_hip(p) * 1e4:.1f}e-4 kg m^2 of its own "
           f"inertia about the hip."]
    if res.choices:
        md += ["", "Gear ratio, a catalogue choice: the continuous fit was run for each; "
               "cost per ratio: " + ", ".join(f"{k:g}: {v:.2f}" for k, v in
                                               res.choices.items()) + "."]
    md += ["", "## Energy budget with the fitted motors", "",
           "| step | take-off vx, vz needed [m/s] | take-off KE [J] | brought in [J] | "
           "to add [J] | motors at peak power could add [J] |", "|---|---|---|---|---|---|"]
    for label, b in (("first (0.43 m, 80 ms, 3 motors)", first),
                     ("second (0.74 m, 67 ms, 6 motors)", second)):
        md.append(f"| {label} | {b.takeoff_vx:.2f}, {b.takeoff_vz:.2f} | "
                  f"{b.takeoff_kinetic_j:.1f} | {b.run_in_kinetic_j:.1f} | "
                  f"{b.needed_from_motors_j:.1f} | {b.motor_max_work_j:.1f} |")
    md += ["", f"Peak power per motor: {first.motor_peak_power_w:.0f} W (V^2 k_t E_g / (4 R k_b)).",
           ""]
    paths = {}
    if sens is not None:
        md += ["## Sensitivity", "", "Change of each observable, in units of its target scale, "
               "when a parameter moves by 10 % of its bound width (central differences at "
               "the fit): the right panel of `calibration.png`.", ""]
    fig, ax = plt.subplots(1, 2 if sens is not None else 1, figsize=(15 if sens is not None
                                                                       else 7, 6))
    ax = np.atleast_1d(ax)
    y = np.arange(len(cfg.targets))
    plain = np.array([r / t.weight if t.weight else 0.0
                      for r, t in zip(res.residuals, cfg.targets)])
    ax[0].barh(y, plain, color=["tab:green" if abs(r) <= 1 else "tab:red" for r in plain])
    labels = [t.name + ("" if t.weight == 1 else f" (weight {t.weight:g})") for t in cfg.targets]
    ax[0].set_yticks(y, labels, fontsize=8)
    ax[0].axvline(0, color="k", lw=0.8)
    for s in (-1, 1):
        ax[0].axvline(s, color="gray", ls=":", lw=0.8)
    lim = max(1.5, float(np.nanmax(np.abs(plain))) * 1.05)
    ax[0].set_xlim(-lim * 1.6, lim)
    for yi, t in zip(y, cfg.targets):
        sym = {"equal": "=", "at_least": ">=", "at_most": "<="}[t.kind]
        ax[0].text(-lim * 1.55, yi, f"{res.observed[t.name]:.3g} (target {sym} {t.value:g})",
                   va="center", fontsize=7, color="dimgray")
    ax[0].invert_yaxis()
    ax[0].set_xlabel("misfit (achieved - target) / scale; one-sided targets are 0 when met;\n"
                     "green: within one scale")
    ax[0].set_title("targets after calibration: achieved values at the left")
    if sens is not None:
        # in target scales; clipped at +-5 so that a target that jumps (a leg whose lift-off
        # switches, a one-sided bound) does not wash out the rest; grey: not computable
        norm = np.clip(sens / np.array([t.scale for t in cfg.targets])[:, None], -5, 5)
        cmap = plt.get_cmap("coolwarm").with_extremes(bad="lightgrey")
        im = ax[1].imshow(np.ma.masked_invalid(norm), cmap=cmap, vmin=-5, vmax=5,
                          aspect="auto")
        ax[1].set_xticks(range(len(names)), names, rotation=40, ha="right", fontsize=8)
        ax[1].set_yticks(y, [t.name for t in cfg.targets], fontsize=8)
        ax[1].set_title("sensitivity: change in target scales when a parameter moves 10 % of "
                        "its bound width\n(clipped at +-5; grey: a perturbed leap was not clean)",
                        fontsize=10)
        fig.colorbar(im, ax=ax[1])
    fig.tight_layout()
    png, mdp, tp = (out / name for name in REPORT_FILES)
    save_figure(fig, png, dpi=110)
    paths["png"] = png
    write_text(mdp, "\n".join(md) + "\n")
    paths["report"] = mdp
    write_text(tp, params_toml(p, f"hexleap parameter set fitted by `hexleap model calibrate "
                               f"{config_name}`;\ncost {res.cost:.3f}. See calibration.md."))
    paths["params"] = tp
    return paths
