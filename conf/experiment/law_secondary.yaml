# @package _global_
# The envelope's secondary axes: look-ahead C and d_safe, per heading rule, static and
# moving obstacles (crowd, density 0.05, U_max = 1 rad/s); 5,000 paired episodes a point.
#   python pipelines/envelope.py study=law_secondary
study: law_secondary
sim:
  episodes: 5000
hydra:
  sweeper:
    params:
      controller.heading_rule: nearest,keep_side,reachable
      controller.look_ahead: 1.5,3,4.5
      controller.d_safe: 0.35,0.5,0.75
      scenario.obstacle_speed_max: 0,0.5
