"""The model's two modes, by name (light: the command line reads them without the kernels).

``paper``: the paper's model as it ran it (massless legs, pure rolling, eq. (8) without a
current limit); ``physical``: ours (leg and rotor inertia, Coulomb stick-slip, the driver's
current limit, a plastic touch-down). :mod:`hexleap.model.stance_dynamics` gives each its
equations."""

MODES = ("paper", "physical")
"""Model modes: the paper's massless-leg, pure-rolling, unlimited-current model, and ours."""
DEFAULT_MODE = "physical"
"""The mode every command and config uses unless told otherwise."""
