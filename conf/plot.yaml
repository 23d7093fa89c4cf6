# pipelines/plot.py: figures of one study.
study: quickstart
study_dir: outputs/studies/${study}
x: null              # swept parameter on the x axis; null: the first one found
formats: [png, pdf]

hydra:
  run:
    dir: outputs/runs/plot-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
