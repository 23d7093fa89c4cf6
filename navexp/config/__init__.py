"""Configuration as data: one frozen dataclass per config group, units and meaning on
every field, and the rules each group checks of its own values.

The modules here import nothing of navexp but :mod:`navexp.errors`: no kernel, no
sampler, no registry. :mod:`navexp.config.groups` holds the robot, sensor and sim
groups, :mod:`navexp.config.integrated` and :mod:`navexp.config.vo` the two
controllers' keys, :mod:`navexp.config.scenarios` the scenarios' and crowd models'.
The whole run (:class:`navexp.run_config.Config`) is composed from them by
registry name in :mod:`navexp.run_config`.
"""
