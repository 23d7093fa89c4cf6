# Independent moving discs in [0, length] x [-width/2, width/2]. Keys, units and
# defaults: navexp.config.scenarios.ScenarioConfig (density, obstacle_speed_max, radii, walls, ...).
defaults:
  - /schema/scenario/crowd@_here_
  - _self_
