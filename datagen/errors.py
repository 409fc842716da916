"""datagen's own errors: one base class the CLI turns into one line and exit code 2.

Anything a user can cause (a bad flag, an unreadable recipe, a corrupt shard, a scene that
does not parse) raises a subclass of `DatagenError` whose message names what was wrong and
how to fix it. Bugs stay ordinary exceptions with tracebacks.
"""


class DatagenError(Exception):
    """A failure the user can fix; the message says how."""

    exit_code = 2


class ConfigError(DatagenError):
    """A flag, recipe or config value is invalid."""


class SceneError(DatagenError):
    """A scene file or annotation cannot be loaded."""


class StoreError(DatagenError):
    """A dataset on disk is missing, locked, corrupt or unwritable."""


class EpisodeSamplingError(Exception):
    """This episode could not be sampled from this scene; the caller tries another.

    Not a `DatagenError`: it is recoverable inside the pipeline and never reaches a user.
    """
