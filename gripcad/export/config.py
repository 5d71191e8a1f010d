"""Export defaults in one documented place: bed, material, filament, mesh-check tolerances.

Every number that decides what a printed part looks like or what the BOM says lives here, with the reason
for its value. Change them through :class:`ExportConfig` (frozen), never by editing call sites.
"""

from __future__ import annotations

from dataclasses import dataclass, field


def _feasibility_bed() -> tuple[float, float]:
    from gripcad.feasibility.config import FeasibilityConfig

    bx, by, _ = FeasibilityConfig().bed_mm
    return (float(bx), float(by))


@dataclass(frozen=True)
class ExportConfig:
    """Tunable export settings. Lengths mm, angles rad, densities g/cm^3."""

    # Print tessellation tolerances live with the other fidelities in gripcad.cad.TESSELLATION["print"].
    #: Bed size [mm] (x, y): the feasibility engine's bed (FeasibilityConfig.bed_mm, a 250 x 210 Prusa MK3/MK4
    #: bed), so the plate is laid out on the bed the bed_fit check used.
    bed_mm: tuple[float, float] = field(default_factory=lambda: _feasibility_bed(), metadata={"unit": "mm"})
    #: Gap between parts on the bed [mm]: 5 mm keeps brims (3-4 mm) from merging.
    part_spacing_mm: float = field(default=5.0, metadata={"unit": "mm", "bounds": (0.0, 50.0)})
    #: PLA density [g/cm^3] (common datasheet value 1.24).
    pla_density_g_cm3: float = field(default=1.24, metadata={"unit": "g/cm^3", "bounds": (0.5, 3.0)})
    #: Steel density [g/cm^3] for pins (BOM masses only).
    steel_density_g_cm3: float = field(default=7.85, metadata={"unit": "g/cm^3", "bounds": (1.0, 20.0)})
    #: Filament diameter [mm].
    filament_diameter_mm: float = field(default=1.75, metadata={"unit": "mm", "bounds": (1.0, 3.0)})
    #: Area [mm^2] below which a triangle counts as degenerate (zero area up to float32 noise on 100 mm parts).
    degenerate_area_mm2: float = field(default=1e-8, metadata={"unit": "mm^2"})
    #: Coplanarity tolerance for "flat face" detection: normals within this angle [rad] and offsets within
    #: ``flat_offset_tol_mm`` are one face. 1e-4 rad is far above float noise of planar B-rep faces.
    flat_angle_tol_rad: float = field(default=1e-4, metadata={"unit": "rad"})
    flat_offset_tol_mm: float = field(default=1e-3, metadata={"unit": "mm"})
    #: Smallest flat face [mm^2] a part may rest on; below it the part has no usable flat face.
    min_flat_area_mm2: float = field(default=20.0, metadata={"unit": "mm^2"})


DEFAULT = ExportConfig()
