"""Crowd-model kernels (plugins, :data:`navexp.contracts.CROWD_MODEL`): one module each,
plus the reactive agents' shared bookkeeping (:mod:`navexp.kernels.crowds.agents`)."""
