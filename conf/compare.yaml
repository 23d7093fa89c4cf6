# pipelines/compare.py: paired comparison of the controllers of one study.
study: quickstart
study_dir: outputs/studies/${study}
by: controller       # the column whose values are paired (e.g. controller.heading_rule)
baseline: vo         # the value the others are compared with
x: null              # swept parameter on the figure's x axis; null: the first one found
formats: [png, pdf]

hydra:
  run:
    dir: outputs/runs/compare-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
