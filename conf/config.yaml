# navexp: one sweep point = one job = one Parquet part in ${study_dir}.
# Groups (robot, controller, scenario, sensor, sim) are typed by navexp/config.py,
# which holds every default;
# overlays (experiment, debug) come after them so that they win.
defaults:
  - config_schema
  - _self_
  - robot: dubins
  - controller: integrated
  - scenario: crowd
  - sensor: default
  - sim: default
  - experiment: null
  - debug: null
  - override hydra/launcher: local  # conf/hydra/launcher/local.yaml (joblib)

study: default
study_dir: outputs/studies/${study}

hydra:
  run:
    dir: outputs/runs/${study}/${now:%Y-%m-%d_%H-%M-%S}
  sweep:
    dir: outputs/multirun/${study}/${now:%Y-%m-%d_%H-%M-%S}
    subdir: ${hydra:job.num}
  job:
    chdir: false
