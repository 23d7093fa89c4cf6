# @package _global_
# The paper's comparison at scale: both controllers over density x obstacle speed,
# 1,000 episodes a point (48 points, 48,000 episodes).
study: comparison
sim:
  episodes: 1000
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.density: 0.02,0.05,0.1,0.15
      scenario.obstacle_speed_max: 0.25,0.5,0.75,1.0,1.25,1.5
