# The Dubins car of the paper (the default). Keys, units and defaults: navexp.config.groups.RobotConfig.
defaults:
  - /schema/robot/default@_here_
  - _self_
