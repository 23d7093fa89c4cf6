# CrowdNav's holonomic robot: a velocity command |v| <= robot.speed (its v_pref), one
# straight segment per period; starts at rest; robot.max_turn_rate does not apply.
# Driven by controller=orca. Keys, units and defaults: navexp.config.groups.RobotConfig.
defaults:
  - /schema/robot/default@_here_
  - _self_
model: holonomic
