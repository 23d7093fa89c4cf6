"""The exceptions that mean "the input is wrong", not "navexp is wrong", and the memory
budget that input is checked against."""

import os

MEMORY_FRACTION = 0.5  # of physical memory: a run may plan to use at most this much


class ConfigError(ValueError):
    """A configuration value breaks a rule; the message names key, value and rule.

    Entry points turn it into one line ``navexp: error: ...`` and exit status 2;
    any other exception is a bug and keeps its traceback.
    """


class StudyError(ConfigError):
    """A study folder that cannot be read as asked, or a file of it that cannot be written
    (the message names folder or file)."""


def memory_limit() -> float:
    """Bytes a run may plan to allocate: ``MEMORY_FRACTION`` of physical memory."""
    return MEMORY_FRACTION * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
