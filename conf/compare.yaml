# pipelines/compare.py: paired comparison of the controllers of one study.
study: quickstart    # the study to compare (its parts in study_dir)
study_dir: outputs/studies/${study}  # the study's folder; reports go to its _reports/
by: controller       # the column whose values are paired (e.g. controller.heading_rule)
baseline: vo         # the value the others are compared with
x: null              # swept parameter on the figure's x axis; null: the first one found
formats: [png, pdf]  # file formats of the figure (matplotlib's: png, pdf, svg, ...)

hydra:
  run:
    dir: outputs/runs/compare-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
