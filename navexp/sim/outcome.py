"""Episode outcomes: exactly one per episode; counts over a batch sum to its size."""

from enum import Enum

from navexp.kernels.records import OUTCOME_COLLISION, OUTCOME_SUCCESS, OUTCOME_TIMEOUT


class Outcome(str, Enum):
    """How an episode ended (values are the ``outcome`` column's strings).

    Members are ordered by their kernel codes (``navexp.kernels.records.OUTCOME_*``).
    """

    SUCCESS = "success"
    COLLISION = "collision"
    TIMEOUT = "timeout"


assert [OUTCOME_SUCCESS, OUTCOME_COLLISION, OUTCOME_TIMEOUT] == [0, 1, 2]
