defaults:
  - sensor_schema
  - _self_
beams: 360        # K
range: 5.0        # R_s, m
fov: 6.283185307179586  # rad (360 degrees)
noise_std: 0.0    # m
dropout: 0.0
