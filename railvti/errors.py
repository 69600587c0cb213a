"""Exception types of the railvti application layer."""

__all__ = [
    "RailvtiError",
    "ConfigError",
    "SimulationError",
    "CheckpointError",
    "CheckpointMismatch",
]


class RailvtiError(Exception):
    """Base class of errors the CLI reports as one line with exit code 2."""


class ConfigError(RailvtiError, ValueError):
    """A configuration value is missing, unknown or of the wrong type."""


class SimulationError(RailvtiError):
    """A run left the range where its model means anything (a non-finite state, a
    displacement far beyond the linear track's range); the message says where."""


class CheckpointError(RailvtiError):
    """A checkpoint is missing, truncated or corrupt, or does not belong to the run
    resumed from it (another configuration or code version)."""


class CheckpointMismatch(CheckpointError):
    """A readable checkpoint of another configuration than the one asked for: the run
    goes on with its own configuration."""
