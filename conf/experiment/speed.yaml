# @package _global_
# Obstacle speed relative to the robot (robot.speed = 1 m/s): 0.25x to 1.5x.
study: speed
sim:
  episodes: 1000
  trace_episodes: 3
scenario:
  density: 0.05
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.obstacle_speed_max: 0.25,0.5,0.75,1.0,1.5
