"""Outputs: CSV tables, strict JSON and report table cells (``tables``), figures (``plots``).

They format the data they are given; the VTK writers are mesh I/O
(:mod:`railvti.mesh.vtkio`).
"""

__all__: list[str] = []
