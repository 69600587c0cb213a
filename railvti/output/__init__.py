"""Outputs: tables and strict JSON, figures, VTK files for ParaView."""

__all__: list[str] = []
