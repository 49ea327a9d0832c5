"""Every error mogbench raises on purpose. The CLI turns these into one-line
messages and a non-zero exit; anything else is a bug and keeps its traceback."""


class MogbenchError(Exception):
    """Base class of all deliberate mogbench errors."""


class InvalidPolygonError(MogbenchError, ValueError):
    """A polygon is not a valid convex object outline."""


class SceneError(MogbenchError, ValueError):
    """A scene file or scene description is invalid."""


class SceneGenerationError(MogbenchError, RuntimeError):
    """Scene sampling could not place every object within its attempt budget."""


class PlanningError(MogbenchError, ValueError):
    """The planner was called with arguments it cannot work with."""


class ModelError(MogbenchError, ValueError):
    """A learned model file is missing, corrupted, tampered with or mismatched."""


class DatasetError(MogbenchError, ValueError):
    """A grasp dataset is missing, malformed or mismatched."""


class BackendError(MogbenchError, RuntimeError):
    """A backend could not be set up or lost its world."""


class ConfigError(MogbenchError, ValueError):
    """A command-line option, experiment file or cell config is invalid."""


class ResultsError(MogbenchError, ValueError):
    """A results directory is unreadable or was written by an incompatible version."""


class SafetyError(MogbenchError, RuntimeError):
    """The physical backend refused or aborted a motion for safety reasons."""


class PerceptionError(MogbenchError, ValueError):
    """An image cannot be turned into a state (wrong shape or type, bad calibration)."""
