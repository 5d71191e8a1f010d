"""Slicer-ready and robot-description export: STL, 3MF, STEP, BOM, URDF (+ Baxter fragment), MJCF.

Nothing heavy is imported here; import the submodules you need (``gripcad.export.stl`` ...), or call
:func:`gripcad.export.export.export_design`, the one entry point ``gripcad export`` and ``design`` use.
"""
