# @package _global_
# Tiny and fast: for CI and for trying a config. Overrides any experiment's size;
# the parts go to outputs/studies/smoke/<study> (study_dir= to choose).
sim:
  episodes: 4
  max_time: 10.0
  trace_episodes: 1
  progress: false
sensor:
  beams: 90
# a smoke run's parts go to a study of their own, never into the real one's folder
study_dir: outputs/studies/smoke/${study}
