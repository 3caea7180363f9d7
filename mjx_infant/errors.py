"""The two errors a user can fix. The CLI prints either as one line and exits with status 2."""


class ConfigError(ValueError):
    """A configuration value is unknown, of the wrong type or out of range; the message names the
    key and the file (or the params file and its entry)."""


class UsageError(RuntimeError):
    """Anything else the user must change before the command can run: an output folder that
    exists, a renderer with no GL, a population that does not divide over the devices."""
