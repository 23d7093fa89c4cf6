# Groups of 2-6 discs moving together, jittering: non-convex, deforming obstacles.
# Keys, units and defaults: navexp.config.scenarios.ScenarioConfig (group_size_min/max, group_spread,
# jitter_amplitude, jitter_frequency, and the crowd keys).
defaults:
  - /schema/scenario/groups@_here_
  - _self_
