# @package hydra.launcher
# The local launcher: joblib with one process per core (numba threads per job = cores / jobs).
defaults:
  - joblib
  - _self_
n_jobs: -1
