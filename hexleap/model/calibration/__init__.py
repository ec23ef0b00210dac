"""Fit the parameters the paper does not give to the numbers it reports.

A calibration config names

* ``[discrete]``: ``"section.key" = [v1, v2, ...]``, one catalogue choice (the gear ratio): the
  continuous fit runs for each value and the best is kept;
* ``[free]``: ``"section.key" = [lo, hi]``, the parameters to fit, with physically plausible
  bounds the config states (and justifies in comments);
* ``[tied]``: ``"section.key" = "section.key"``, parameters that follow another (k_t = k_b);
* ``[protocol]``: the two-step leap the targets are measured on (touch-down heights, the
  second step's pitch, the sweeps of Figs. 3, 4 and 6);
* ``[targets]``: ``name = {value, scale, weight, kind}``, ``kind`` one of ``equal`` (residual
  (achieved - value) / scale), ``at_least`` and ``at_most`` (one-sided, zero when met);
* optionally ``base = "other.toml"``: start from that config and change only what this one
  gives (:func:`hexleap.files.read_config`, as for every config: tables merged key by key).

:func:`observe` runs the protocol for one parameter set and returns every observable;
:func:`calibrate` fits with ``scipy.optimize.differential_evolution`` (global, within the
bounds) and polishes with ``scipy.optimize.least_squares``;
:func:`hexleap.report.calibration_report.write_report` writes the Markdown + PNG report and the
fitted parameter file.

Modules, one job each: :mod:`.config` (reading a config), :mod:`.protocol` (the two-step
protocol and its observables), :mod:`.fit` (the optimiser).
"""

from hexleap.model.calibration.config import (
                                              FAIL_RESIDUAL,
                                              CalibrationConfig,
                                              Target,
                                              load_config,
)
from hexleap.model.calibration.fit import (
                                              CalibrationResult,
                                              calibrate,
                                              residuals,
                                              sensitivity,
)
from hexleap.model.calibration.protocol import OBSERVABLES, T_MAX, Protocol, observe

__all__ = ["CalibrationConfig", "CalibrationResult", "FAIL_RESIDUAL", "OBSERVABLES", "Protocol",
           "T_MAX", "Target", "calibrate", "load_config", "observe", "residuals",
           "sensitivity"]
