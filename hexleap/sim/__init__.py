"""The MuJoCo robot in closed loop: the step loop with named accessors and warning checks
(:mod:`~hexleap.sim.simulation`), experiment configs, the benchmark, the Fig. 9 plate rig and
the flexible leg's fit (:mod:`~hexleap.sim.plate_test`, :mod:`~hexleap.sim.leg_fit`), and the
stride-map measurement (:mod:`~hexleap.sim.stride_map`). Results leave as data files
(``hexleap/data/*.toml``) and reach figures through :mod:`hexleap.report`."""
