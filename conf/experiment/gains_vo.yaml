# @package _global_
# VO gains: horizon x candidates, into the same study as experiment=gains.
study: gains
sim:
  episodes: 1000
scenario:
  density: 0.05
hydra:
  sweeper:
    params:
      controller: vo
      controller.horizon: 2.0,5.0,10.0
      controller.candidates: 11,21,41
