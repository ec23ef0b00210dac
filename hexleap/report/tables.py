"""Markdown tables of measured results (the robot side)."""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from hexleap.sim.plate_test import PlateTest


def leg_calibration_table(tests: dict[str, "PlateTest"]) -> str:
    """Model force and each variant's force and error at every Fig. 9 point (``*``: the
    model's contact is off the toe)."""
    names = list(tests)
    first = tests[names[0]]
    head = "| contact [deg] | deflection [mm] | model [N] | " + " | ".join(
        f"{n} [N] (err)" for n in names) + " |"
    sep = "|" + "---|" * (3 + len(names))
    rows = [head, sep]
    for i, c in enumerate(first.contacts_deg):
        for j in range(first.force.shape[1]):
            cells = [f"{c:.0f}", f"{1000 * first.deflection[i, j]:.2f}",
                     f"{first.model_force[i, j]:.2f}"]
            for n in names:
                t = tests[n]
                mark = "" if t.on_rim[i, j] else " *"
                cells.append(f"{t.force[i, j]:.2f} ({100 * t.relative_error[i, j]:+.1f} %){mark}")
            rows.append("| " + " | ".join(cells) + " |")
    return "\n".join(rows)
