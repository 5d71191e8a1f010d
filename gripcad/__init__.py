"""gripcad: design 3-D-printable adaptive grippers for hard-to-grasp objects.

Data flow (one subpackage per step):
objects -> templates (params) -> cad (solids, meshes) -> kinematics (poses) -> feasibility
-> grasp (sampling, closing, metrics) -> optimise -> export / report.

Importing this package is cheap: no CAD kernel, fcl or plotting is imported here.
"""

__version__ = "0.1.0"
