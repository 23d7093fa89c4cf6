# @package _global_
# Success and collision against crowd density, both controllers, crowd and groups.
study: density
sim:
  episodes: 1000
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario: crowd,groups
      scenario.density: 0.0,0.02,0.05,0.1,0.15,0.2
