# @package _global_
# The reconstruction choices of the integrated controller, measured: heading rule x
# orbit escape x scenario x density x obstacle speed, 10,000 paired episodes a point
# (the same crowds for every variant). Then:
#   python pipelines/compare.py study=law by=controller.heading_rule baseline=nearest
#   python pipelines/compare.py study=law by=controller.orbit_escape baseline=true
study: law
controller:
  heading_rule: nearest
sim:
  episodes: 10000
hydra:
  sweeper:
    params:
      controller.heading_rule: nearest,keep_side,reachable
      controller.orbit_escape: true,false
      scenario: crowd,groups
      scenario.density: 0.02,0.05,0.1
      scenario.obstacle_speed_max: 0,0.25,0.5,1.0
