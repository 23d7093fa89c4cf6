# Keys, units and defaults: navexp.config.RobotConfig.
defaults:
  - /schema/robot/default@_here_
  - _self_
