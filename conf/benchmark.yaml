# pipelines/benchmark.py: throughput of the episode kernels on the crowd scenario.
out: outputs/benchmarks/benchmark.json  # the JSON records are written here
controllers: [integrated, vo]  # the controllers measured
obstacles: [10, 50, 200]  # crowd sizes of the throughput cells
beams: [90, 360, 1440]  # scan sizes of the throughput cells
episodes: 128         # per throughput measurement (one chunk)
max_time: 30.0        # s per episode in throughput runs
numpy_episodes: 2     # plain-NumPy reference episodes (slow)
study_episodes: 10000 # the study-point measurement (100 s max time)
study_obstacles: 16   # the default crowd (density 0.05)
crowd_agents: [5, 20, 50, 200]  # reactive crowds alone vs pyrvo / PySocialForce (1 thread)
crowd_only: false     # true: only the crowd records
stages_only: false    # true: only the stage records (each stage timed in a kernel variant)
end_to_end_only: false  # true: only the end-to-end record (not in the full run: about 3.5 min)
end_to_end:           # one study point through the pipeline: sampling, kernel, rows, writing
  controller: integrated  # the controller of that point
  obstacles: 200        # its crowd size
  episodes: 1000000     # its episodes

hydra:
  run:
    dir: outputs/runs/benchmark/${now:%Y-%m-%d_%H-%M-%S}
  output_subdir: null
  job:
    chdir: false
