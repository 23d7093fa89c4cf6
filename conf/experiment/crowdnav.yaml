# @package _global_
# CrowdNav's evaluation setting (Chen et al., ICRA 2019; its env.config): circle
# crossing with 5 ORCA humans, robot radius 0.3 m, success within the robot's radius of
# the goal, 25 s time limit; both controllers, humans blind to the robot or not:
#   python pipelines/simulate.py -m experiment=crowdnav controller=integrated,vo \
#       scenario.robot_visible=true,false
# Their robot is holonomic, ours a Dubins car: compare trends, not numbers.
# CrowdNav's own semantics where navexp has them as options: 0.25 s steps, ORCA sees
# every radius 0.01 m larger, its preferred velocity slows within 1 m of the goal, the
# start noise is +-0.5 v_pref, the timeout comes at time_limit - 1 s, ahead of collision
# and goal. Not yet CrowdNav's: its collision check, the robot's velocity as the humans
# see it (README, "Crossing scenarios").
defaults:
  - override /scenario: circle_crossing
study: crowdnav
robot:
  radius: 0.3
scenario:
  target_radius: 0.3
  orca_radius_buffer: 0.01
  orca_goal_approach: crowdnav
  start_noise_rule: speed
sim:
  dt: 0.25
  timeout_rule: crowdnav
  episodes: 10000
  max_time: 25.0
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.robot_visible: true,false
