"""The virtual lab: instrumented trials, batch experiments, recordings and reports."""
