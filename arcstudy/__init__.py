"""arcstudy: foot-shape studies of an underactuated arc-footed biped."""

import logging as _logging
import sys as _sys

__version__ = "0.1.0"

#: The logger of a cold cache's one-off work: each kernel's compilation (``sim.compile``), logged as
#: it starts.
COLD_START_LOGGER = "arcstudy.cold_start"


def print_cold_start() -> "_logging.Handler | None":
    """Print a cold cache's one-off work on stderr from now on (``arcstudy sweep`` does first, so
    an empty cache says what it waits for within a second); nothing when the logger already has a
    handler. Returns the handler added, or None."""
    logger = _logging.getLogger(COLD_START_LOGGER)
    if logger.handlers:
        return None
    handler = _logging.StreamHandler(_sys.stderr)
    handler.setFormatter(_logging.Formatter("arcstudy: %(message)s"))
    logger.addHandler(handler)
    logger.setLevel(_logging.INFO)
    return handler
