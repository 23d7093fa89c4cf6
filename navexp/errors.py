"""The one exception type that means "the configuration is wrong", not "navexp is wrong"."""


class ConfigError(ValueError):
    """A configuration value breaks a rule; the message names key, value and rule.

    Entry points turn it into one line ``navexp: error: ...`` and exit status 2;
    any other exception is a bug and keeps its traceback.
    """


class StudyError(ConfigError):
    """A study folder that cannot be read as asked (the message names folder or file)."""
