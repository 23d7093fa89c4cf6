# The integrated-representation controller. Keys, units and defaults:
# navexp.config.integrated.IntegratedControllerConfig (d_safe, look_ahead, gain, fallback, orbit_escape).
defaults:
  - /schema/controller/integrated@_here_
  - _self_
