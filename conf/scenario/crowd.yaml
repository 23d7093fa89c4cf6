# Independent moving discs in [0, length] x [-width/2, width/2] (ALGORITHM.md section 8).
defaults:
  - crowd_schema
  - _self_
name: crowd
density: 0.05             # obstacles per m^2
obstacle_speed_max: 0.5   # m/s
walls: none               # none | corridor
