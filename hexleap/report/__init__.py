"""Figures and tables for people: every PNG and Markdown table the package writes comes from
here (:mod:`hexleap.report.figures`, :mod:`hexleap.report.tables`), fed with measured results;
nothing here runs a simulation."""
