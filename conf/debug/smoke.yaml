# @package _global_
# Tiny and fast: for CI and for trying a config. Overrides any experiment's size.
sim:
  episodes: 4
  max_time: 10.0
  trace_episodes: 1
  progress: false
sensor:
  beams: 90
