"""Planning for the running-to-leaping transition (paper Sec. IV).

:mod:`hexleap.planning.stride_regulator` holds the stride-length regulation of eqs. (15)-(20):
how many strides the regulation needs, the distance discrepancy to even out, the adjusted stride,
the distance estimate from range readings and the stride-length / slow-swing-angle map.
:mod:`hexleap.planning.stride_map_file` reads a measured stride map (the MuJoCo robot's ships as
``hexleap/data/robot_stride_map.toml``): planning reads data and never imports the simulation.
``hexleap plan stride`` (:mod:`hexleap.cli.plan`) prints it.
"""
