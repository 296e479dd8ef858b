"""Compatibility import: one emergent-stop trial now lives in :mod:`hrpstop.stopping.trial`."""

from hrpstop.stopping.methods import list_methods
from hrpstop.stopping.trial import run_stop_trial

__all__ = ["METHODS", "run_stop_trial"]

METHODS = list_methods()
