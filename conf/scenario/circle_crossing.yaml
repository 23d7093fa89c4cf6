# CrowdNav's circle crossing: `humans` agents (default 5) start on a circle of radius
# 4 m (+-0.5 m noise) and walk to the opposite point while the robot crosses from
# (0, -4) to (0, 4). ORCA humans by default (crowd_model: orca | social_force), blind to
# the robot unless robot_visible. Keys, units and defaults:
# navexp.config.scenarios.CrossingScenarioConfig.
defaults:
  - /schema/scenario/circle_crossing@_here_
  - _self_
