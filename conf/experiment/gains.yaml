# @package _global_
# Controller gains. Integrated: look_ahead x gain. For the VO baseline run
#   python pipelines/simulate.py -m experiment=gains controller=vo \
#     'controller.horizon=2,5,10' 'controller.candidates=11,21,41'
study: gains
sim:
  episodes: 1000
scenario:
  density: 0.05
hydra:
  sweeper:
    params:
      controller: integrated
      controller.look_ahead: 1.5,3.0,4.5
      controller.gain: 1.0,3.0,10.0
