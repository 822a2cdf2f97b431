"""The project's exception base (the bottom layer: it imports nothing of the package).

Every error the project raises on purpose derives from :class:`SleeperstudyError`; each
class keeps the built-in base it had (``ValueError``, ``RuntimeError``), so ``except
ValueError`` and ``pytest.raises(ValueError)`` still catch it. The CLI prints a
``SleeperstudyError`` (and a pydantic validation error) as one line and lets anything else
through as an internal error: a bug is never mistaken for bad input.
"""


class SleeperstudyError(Exception):
    """An expected failure with a message that says what to change."""


class ConfigError(SleeperstudyError, ValueError):
    """A configuration or argument that cannot run, found before any computation."""


class ResultsError(SleeperstudyError, ValueError):
    """Stored runs that cannot give what was asked (none finished, no summary, no state)."""


class NotFoundError(SleeperstudyError, FileNotFoundError):
    """A run folder or file the command needs does not exist (yet)."""


class StorageError(SleeperstudyError, OSError):
    """The store cannot be written (read-only, full, gone); what was written before is intact."""
