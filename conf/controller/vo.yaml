# The velocity-obstacle baseline (ALGORITHM.md section 5).
defaults:
  - vo_schema
  - _self_
name: vo
d_safe: 0.5               # m
horizon: 5.0              # tau, s
candidates: 21            # M
shape: enclosing          # enclosing | members
velocity_noise_std: 0.0   # m/s
wall_disc_radius: 0.25    # m
