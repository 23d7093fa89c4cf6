# pipelines/replay.py: re-simulate one stored episode and animate it.
#   python pipelines/replay.py study=quickstart episode=267 [controller=vo] [scenario.density=0.05]
# Run keys given here (controller, scenario.density, ...) pick the sweep point; the
# episode is re-simulated from its part's stored config, not from these defaults.
defaults:
  - replay_schema
  - _self_
  - robot: dubins
  - controller: integrated
  - scenario: crowd
  - sensor: default
  - sim: default

study: quickstart    # the study whose part holds the episode
study_dir: outputs/studies/${study}  # the study's folder; animations go to its _replays/
formats: [gif]       # gif (Pillow); mp4 too where ffmpeg is found

hydra:
  run:
    dir: outputs/runs/replay-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
