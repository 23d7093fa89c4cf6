# Keys, units and defaults: navexp.config.groups.SimConfig.
defaults:
  - /schema/sim/default@_here_
  - _self_
