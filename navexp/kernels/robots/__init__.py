"""Robot models: how a controller's action moves the robot (:data:`navexp.contracts.ROBOT_MODEL`)."""
