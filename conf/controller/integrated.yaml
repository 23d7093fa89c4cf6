# The integrated-representation controller (ALGORITHM.md section 4).
defaults:
  - integrated_schema
  - _self_
name: integrated
d_safe: 0.5         # m
look_ahead: 3.0     # C, m (<= sensor.range)
gain: null          # k, 1/s; null means 1 / sim.dt
fallback: longest_range  # longest_range | turn
orbit_escape: true  # go straight while the free target is inside the turning circle
