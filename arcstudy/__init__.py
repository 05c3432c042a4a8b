"""arcstudy: foot-shape studies of an underactuated arc-footed biped."""
__version__ = "0.1.0"
