"""navexp: Monte Carlo studies of robot navigation through crowds.

The integrated-representation controller of Savkin & Wang (2014) against the
velocity-obstacle baseline, batched in numba. Entry point: :func:`run_batch`.
"""

__version__ = "0.1.0"

from navexp import imported_source  # noqa: E402, F401  (first: it keeps each module's text)
from navexp.environment import (  # noqa: E402
    exit_on_bad_environment,
    plain_numba_messages,
    sleeping_openmp_threads,
)

exit_on_bad_environment()  # all three before numba is imported
plain_numba_messages()
sleeping_openmp_threads()

from navexp.errors import ConfigError  # noqa: E402
from navexp.run_config import Config, config_from_dict, validate  # noqa: E402
from navexp.sim.batch import run_batch, run_batch_with_traces  # noqa: E402

__all__ = [
    "Config",
    "ConfigError",
    "config_from_dict",
    "run_batch",
    "run_batch_with_traces",
    "validate",
]
