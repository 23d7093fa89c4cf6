# pipelines/plot.py: figures of one study.
study: quickstart      # the study to draw (its parts in study_dir)
study_dir: outputs/studies/${study}  # the study's folder; figures go to its _figures/
x: null              # swept parameter on the x axis; null: the first one found
formats: [png, pdf]  # file formats of each figure (matplotlib's: png, pdf, svg, ...)

hydra:
  run:
    dir: outputs/runs/plot-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
