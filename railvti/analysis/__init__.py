"""Analyses of a track or a coupled model: static, receptance, transient, mesh convergence."""

__all__: list[str] = []
