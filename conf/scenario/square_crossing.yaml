# CrowdNav's square crossing: humans start on one side of a 10 m square and walk to a
# point on the other side while the robot crosses from (0, -4) to (0, 4). Keys, units
# and defaults: navexp.config.scenarios.CrossingScenarioConfig.
defaults:
  - /schema/scenario/square_crossing@_here_
  - _self_
