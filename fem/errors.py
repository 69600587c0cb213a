"""Exception types of the finite-element core."""

__all__ = ["FemError", "ConvergenceError", "SolverError"]


class FemError(ValueError):
    """Invalid input to a finite-element routine."""


class ConvergenceError(RuntimeError):
    """An iterative procedure (Newton, eigen-solver) failed to converge.

    Attributes
    ----------
    system : int or None
        Which of the systems stepped together failed (:meth:`HHT.step_many
        <railvti.fem.hht.HHT.step_many>`), or None.
    """

    system: int | None = None


class SolverError(RuntimeError):
    """A linear solver failed (e.g. matrix not positive definite)."""
