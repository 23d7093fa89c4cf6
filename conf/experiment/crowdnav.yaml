# @package _global_
# CrowdNav's evaluation setting (Chen et al., ICRA 2019; its env.config): circle
# crossing with 5 ORCA humans, robot radius 0.3 m, success within the robot's radius of
# the goal, 25 s time limit; both controllers, humans blind to the robot or not:
#   python pipelines/simulate.py -m experiment=crowdnav controller=integrated,vo \
#       scenario.robot_visible=true,false
# Their robot is holonomic, ours a Dubins car: compare trends, not numbers.
defaults:
  - override /scenario: circle_crossing
study: crowdnav
robot:
  radius: 0.3
scenario:
  target_radius: 0.3
sim:
  episodes: 10000
  max_time: 25.0
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.robot_visible: true,false
