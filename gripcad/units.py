"""Units used throughout gripcad, and the only conversion helpers.

Conventions (converted once, at the boundary where data enters or leaves):

* length: millimetres (mm) everywhere: CAD, meshes, kinematics, contacts, STL. URDF/MJCF writers
  convert to metres on the way out.
* angle: radians inside; degrees only at the user's edge (CLI flags, reports) and are named ``*_deg``.
* force: newtons (N); torque: N*mm inside (N*m only where a datasheet is quoted); mass: kg.
* density: g/cm^3 at the user's edge, kg/mm^3 inside.

A user-facing key carries its unit as a suffix: ``palm_width_mm``, ``object_mass_kg``.
"""

from __future__ import annotations

import math

MM_PER = {"mm": 1.0, "cm": 10.0, "m": 1000.0, "in": 25.4}
"""How many millimetres one unit of each supported length unit is."""

G0 = 9.80665
"""Standard gravity, m/s^2."""

KGF_CM_TO_NMM = G0 * 10.0
"""1 kgf*cm in N*mm (servo datasheets quote stall torque in kgf*cm)."""


def to_mm(value: float, unit: str) -> float:
    """Convert a length in ``unit`` (mm, cm, m, in) to mm."""
    return value * MM_PER[unit]


def mm_to_m(value_mm):
    """mm -> m (URDF/MJCF boundary)."""
    return value_mm * 1e-3


def deg(rad):
    """rad -> deg (user's edge only)."""
    return rad * (180.0 / math.pi)


def rad(deg_):
    """deg -> rad (user's edge only)."""
    return deg_ * (math.pi / 180.0)


def g_cm3_to_kg_mm3(rho_g_cm3: float) -> float:
    """Density g/cm^3 -> kg/mm^3."""
    return rho_g_cm3 * 1e-6
