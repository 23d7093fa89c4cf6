# pipelines/compare.py: paired comparison of the controllers of one study.
study: quickstart
study_dir: outputs/studies/${study}
baseline: vo         # the controller the others are compared with
x: null              # swept parameter on the figure's x axis; null: the first one found
formats: [png, pdf]

hydra:
  run:
    dir: outputs/runs/compare-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
