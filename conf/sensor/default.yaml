# Keys, units and defaults: navexp.config.groups.SensorConfig.
defaults:
  - /schema/sensor/default@_here_
  - _self_
