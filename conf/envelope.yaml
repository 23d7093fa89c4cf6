# pipelines/envelope.py: the safety envelope of an integrated-controller study.
study: law           # the study to draw (its parts in study_dir)
study_dir: outputs/studies/${study}  # the study's folder; figures go to its _figures/
by: controller.heading_rule  # one panel column per value
scenario_name: crowd  # the scenario whose rows are drawn (not scenario=: Hydra's group)
controller_name: integrated  # the controller whose envelope it is (one at a time: never pooled)
escape_search: 100   # collisions per point searched for an escape (navexp.analysis.avoidability); 0: none
escape_seed: 0       # seed of the sample of collisions searched
formats: [png, pdf]  # file formats of the figure (matplotlib's: png, pdf, svg, ...)

hydra:
  run:
    dir: outputs/runs/envelope-${study}/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
