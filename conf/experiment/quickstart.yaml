# @package _global_
# The first study a new user runs: both controllers over three crowd densities,
# 10,000 episodes a point (under a minute on 2 cores, numba compilation included).
study: quickstart
sim:
  episodes: 10000
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.density: 0.02,0.05,0.1
