"""Feasibility of a gripper design on its true part meshes at true poses: solid validity, printability, jaw gap,
actuation, and interference over the whole motion, each a graded :class:`Check`; see ``evaluate``.

Importing this package is cheap (numpy only); fcl, manifold3d, trimesh and the CAD kernel load on first use.
"""

from gripcad.feasibility.config import FeasibilityConfig
from gripcad.feasibility.evaluate import evaluate, evaluate_full
from gripcad.feasibility.result import Check, FeasibilityReport

__all__ = ["Check", "FeasibilityConfig", "FeasibilityReport", "evaluate", "evaluate_full"]
