# @package _global_
# Real crowds: both controllers in the five recorded scenes, 1,000 episodes each.
defaults:
  - override /scenario: pedestrians
study: pedestrians
sim:
  episodes: 1000
  max_time: 60.0
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.dataset: eth,hotel,zara1,zara2,univ
