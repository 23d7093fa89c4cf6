# @package _global_
# The safety envelope's turning-radius axis, into the `law` study (whose points hold
# U_max = 1 rad/s): heading rule x U_max x obstacle speed x density (0.02, 0.05), static
# obstacles included, 10,000 paired episodes a point. Then:
#   python pipelines/envelope.py study=law
study: law
sim:
  episodes: 10000
hydra:
  sweeper:
    params:
      controller.heading_rule: nearest,keep_side,reachable
      robot.max_turn_rate: 0.5,2,4
      scenario.obstacle_speed_max: 0,0.25,0.5,1.0
      scenario.density: 0.02,0.05
