"""Controller kernels (plugins, :data:`navexp.contracts.CONTROLLER`): one module each."""
