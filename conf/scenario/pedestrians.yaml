# Recorded pedestrians (ETH/UCY, shipped with navexp) replayed as moving discs.
# They do not react to the robot.
defaults:
  - pedestrians_schema
  - _self_
name: pedestrians
dataset: eth              # eth | hotel | zara1 | zara2 | univ
data_file: null           # or a path to another file in the same format
pedestrian_radius: 0.25   # m
target_radius: 0.5        # m
min_distance: 8.0         # m, start to target
max_distance: 15.0        # m
start_clearance: 0.5      # m, starts this close to a pedestrian are resampled
min_recording_left: 30.0  # s
