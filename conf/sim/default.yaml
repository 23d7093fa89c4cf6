defaults:
  - sim_schema
  - _self_
dt: 0.1               # s
max_time: 100.0       # s
episodes: 100
seed: 0
stop_on_collision: true
trace_episodes: 0
chunk_size: 256
threads: 0            # 0: cores / jobs
overwrite: false
progress: true
