"""Figures, tables and reports for people: every PNG and Markdown table the package writes
comes from here, fed with measured results; nothing here runs a simulation.

* :mod:`~hexleap.report.figures`, :mod:`~hexleap.report.tables`: the robot side (leg
  calibration, stride map); :mod:`~hexleap.report.model_figures`: the model's studies;
* :mod:`~hexleap.report.lab_report`: ``hexleap report DIR``, composed of the sections
  :mod:`~hexleap.report.repeatability` (Fig. 11) and :mod:`~hexleap.report.model_vs_robot`
  (Fig. 12), the figures of :mod:`~hexleap.report.lab_figures` and the Fig. 13 filmstrip
  (:mod:`~hexleap.report.filmstrip`: MuJoCo's offscreen renderer re-posing a recorded trial);
  :mod:`~hexleap.report.trial_view` reads one stored trial, :mod:`~hexleap.report.paper_numbers`
  the paper's numbers (shipped in ``hexleap/data``);
* :mod:`~hexleap.report.document`: the HTML + Markdown document.

Imports read one way: this package reads the lab's results; nothing below it imports it.
"""
