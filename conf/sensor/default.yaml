# Keys, units and defaults: navexp.config.SensorConfig.
defaults:
  - /schema/sensor/default@_here_
  - _self_
