# Recorded pedestrians (ETH/UCY, shipped with navexp) replayed as moving discs; they do
# not react to the robot (crowd_model: replay; orca or social_force make them react).
# Keys, units and defaults: navexp.config.scenarios.PedestrianScenarioConfig
# (dataset: eth | hotel | zara1 | zara2 | univ, data_file, pedestrian_radius, ...).
defaults:
  - /schema/scenario/pedestrians@_here_
  - _self_
