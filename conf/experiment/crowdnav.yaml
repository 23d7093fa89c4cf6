# @package _global_
# CrowdNav's evaluation setting (Chen et al., ICRA 2019; its env.config): circle
# crossing with 5 ORCA humans, robot radius 0.3 m, success within the robot's radius of
# the goal, 25 s time limit; both controllers, humans blind to the robot or not:
#   python pipelines/simulate.py -m experiment=crowdnav controller=integrated,vo \
#       scenario.robot_visible=true,false
# CrowdNav's own robot and policy, its published ORCA row (docs/crowds.md, "Crossing scenarios"):
#   python pipelines/simulate.py -m experiment=crowdnav controller=orca robot=holonomic \
#       scenario.robot_visible=false
# CrowdNav's semantics, each a navexp option: 0.25 s steps, ORCA sees every radius 0.01 m
# larger, its preferred velocity slows within 1 m of the goal, the start noise is
# +-0.5 v_pref, the timeout comes at time_limit - 1 s, its one-period collision check,
# the humans see the robot's last-period velocity.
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
  robot_velocity_rule: last_period
sim:
  dt: 0.25
  timeout_rule: crowdnav
  collision_rule: crowdnav
  episodes: 10000
  max_time: 25.0
  trace_episodes: 3
hydra:
  sweeper:
    params:
      controller: integrated,vo
      scenario.robot_visible: true,false
