"""mesh (installed as ``railvti.mesh``): geometry, topology and mesh I/O only.

Modules: ``track3d`` (graded hexahedral mesh of the 3D track, Fig. 4: geometry,
material and region ids, boundary faces, hanging nodes), ``grading`` (graded node
lines), ``vtkio`` (``.vtu``/``.pvd`` writers and off-screen PNG rendering). What
the materials are and how the track is assembled belongs to ``railvti.track``.
"""

__all__: list[str] = []
