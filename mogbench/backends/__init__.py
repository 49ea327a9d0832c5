"""Worlds the harness can drive. See ``base.Backend``."""

from mogbench.backends.base import Backend, Observation, Outcome, Uncertainty

__all__ = ["Backend", "Observation", "Outcome", "Uncertainty"]
