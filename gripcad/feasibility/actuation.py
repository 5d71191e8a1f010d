"""Actuation and mounting: pad force from the servo's stall torque through the drive, servo travel over the
stroke, and the gripper's mass against the arm's payload."""

from __future__ import annotations

import numpy as np


def pad_force_n(kin, q: np.ndarray, stall_torque_nmm: float) -> np.ndarray:
    """Pad normal force (N) at driver angles q (n,) rad when the servo gives its stall torque (N*mm)."""
    return stall_torque_nmm * np.asarray(kin.driver_torque_ratio(q), dtype=np.float64)


def servo_travel_needed_rad(kin, q_open: float, q_closed: float) -> float:
    """Servo rotation (rad) that takes the driver from ``q_open`` to ``q_closed``."""
    s = np.asarray(kin.servo_from_driver_rad(np.array([q_open, q_closed])), dtype=np.float64)
    return float(abs(s[1] - s[0]))


def part_mass_kg(volume_mm3: float, material: str, *, pla_g_cm3: float, steel_g_cm3: float) -> float:
    """Mass (kg) of one piece: PLA or steel from its mesh volume; purchased parts count 0 here (the servo is
    added from its datasheet mass)."""
    rho = {"PLA": pla_g_cm3, "steel": steel_g_cm3}.get(material, 0.0)
    return float(volume_mm3) * rho * 1e-6
