defaults:
  - robot_schema
  - _self_
speed: 1.0          # V, m/s
max_turn_rate: 1.0  # U_max, rad/s
radius: 0.25        # m
