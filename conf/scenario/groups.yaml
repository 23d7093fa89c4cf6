# Groups of 2-6 discs moving together, jittering: non-convex, deforming obstacles.
defaults:
  - crowd_schema
  - _self_
name: groups
density: 0.05             # groups per m^2
obstacle_speed_max: 0.5   # m/s
group_size_min: 2
group_size_max: 6
group_spread: 0.6         # m
jitter_amplitude: 0.15    # m
jitter_frequency: 1.0     # rad/s
walls: none
