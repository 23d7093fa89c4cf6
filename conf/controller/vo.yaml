# The velocity-obstacle baseline. Keys, units and defaults: navexp.config.vo.VOControllerConfig
# (d_safe, horizon, candidates, shape, velocity_noise_std, wall_disc_radius).
defaults:
  - /schema/controller/vo@_here_
  - _self_
