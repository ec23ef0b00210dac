"""Figures and tables for people: every PNG and Markdown table the package writes comes from
here, fed with measured results; nothing here runs a simulation.

* :mod:`~hexleap.report.figures`, :mod:`~hexleap.report.tables`: the robot side (leg
  calibration, stride map);
* :mod:`~hexleap.report.lab_figures`: the lab report's Figs. 10-12 and the outcomes against
  the drawn parameters; :mod:`~hexleap.report.filmstrip`: the Fig. 13 filmstrip (MuJoCo's
  offscreen renderer re-posing a recorded trial; it draws, it does not simulate);
* :mod:`~hexleap.report.document`: the HTML + Markdown document.

Imports read one way: this package reads the lab's results (:mod:`hexleap.lab.analysis`);
the lab imports it only where a report is written (:mod:`hexleap.lab.report`, composed from
these pieces, and the main job).
"""
