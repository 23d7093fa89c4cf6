# Keys, units and defaults: navexp.config.SimConfig.
defaults:
  - /schema/sim/default@_here_
  - _self_
