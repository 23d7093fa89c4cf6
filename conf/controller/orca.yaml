# CrowdNav's ORCA robot policy: the robot as an ORCA agent among the humans it sees
# (needs robot=holonomic). Keys, units and defaults: navexp.config.orca_robot.OrcaControllerConfig
# (d_safe, neighbor_dist, max_neighbors, time_horizon, safety_space, radius_buffer,
# goal_approach).
defaults:
  - /schema/controller/orca@_here_
  - _self_
