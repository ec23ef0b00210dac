"""Package data: the default robot parameter set."""
