"""The discrepancy workflow: localise the gap to measured data, name the missing effect, add it."""
from .workflow import Result, run

__all__ = ["Result", "run"]
