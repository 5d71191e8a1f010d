"""The underactuated planar 5-bar finger (Robotiq 2F-85 / MuJoCo Menagerie topology), in the x-z plane.

Loop: ground (base pivots A, B) - driver (A -> C, actuated, angle q_driver) - coupler (C -> E) -
follower (E -> D, carries the pad) - spring_link (D -> B, angle q_spring) - ground.

The geometry is given in the *reference state* (q_driver = q_spring = 0, fully open). Every link turns by
its own angle from that state; angles follow :mod:`gripcad.kinematics.planar` (+x towards +z, so for the
right finger, closing is positive). In free space the coupler rests on its hard stop, the loop is a
parallelogram and ``q_spring == q_driver``: the follower translates. When the spring link is blocked
(``q_spring`` frozen) and the driver turns on, C moves, E is found by circle-circle intersection about C and D
(continuous branch), and the follower rotates about D (curl, positive = towards the closing direction).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from gripcad.kinematics.planar import angle2, as_states, circle_circle, cross2, rotate2, wrap_angle


@dataclass(frozen=True)
class FiveBarState:
    """Solved link placements for m states (all mm / rad, x-z plane, gripper frame of the right finger).

    c, d, e : (m, 2) pin positions; theta_driver, theta_spring, theta_coupler, theta_follower : (m,) rotations
    of each link from its reference orientation. ``ok`` (m,) is False where the loop does not close (NaN rows).
    """

    c: np.ndarray
    d: np.ndarray
    e: np.ndarray
    theta_driver: np.ndarray
    theta_spring: np.ndarray
    theta_coupler: np.ndarray
    theta_follower: np.ndarray
    ok: np.ndarray


@dataclass(frozen=True)
class FiveBar:
    """Reference-state geometry of one finger loop. a, b, c0, d0, e0 : (2,) mm (x, z)."""

    a: tuple[float, float]
    b: tuple[float, float]
    c0: tuple[float, float]
    d0: tuple[float, float]
    e0: tuple[float, float]

    @property
    def coupler_length(self) -> float:
        return float(np.hypot(*np.subtract(self.e0, self.c0)))

    @property
    def follower_length(self) -> float:
        return float(np.hypot(*np.subtract(self.e0, self.d0)))

    @property
    def branch(self) -> float:
        """Which of the two circle-circle solutions the reference state is on (+1 / -1)."""
        s = cross2(np.subtract(self.d0, self.c0), np.subtract(self.e0, self.c0))
        return 1.0 if s >= 0 else -1.0

    def closes(self) -> bool:
        """True if the reference state is a proper (non-degenerate) loop."""
        return self.coupler_length > 1e-6 and self.follower_length > 1e-6 and abs(
            cross2(np.subtract(self.d0, self.c0), np.subtract(self.e0, self.c0))) > 1e-6

    def solve(self, q_driver_rad, q_spring_rad) -> FiveBarState:
        """Solve the loop for m states (q arrays broadcast together). No closure -> NaN rows, ok False."""
        qd, qs = as_states(q_driver_rad, q_spring_rad)
        a = np.asarray(self.a, dtype=np.float64)
        b = np.asarray(self.b, dtype=np.float64)
        c0 = np.asarray(self.c0, dtype=np.float64)
        d0 = np.asarray(self.d0, dtype=np.float64)
        e0 = np.asarray(self.e0, dtype=np.float64)
        c = a + rotate2(c0 - a, qd)
        d = b + rotate2(d0 - b, qs)
        e = circle_circle(c, self.coupler_length, d, self.follower_length, self.branch)
        th_f = wrap_angle(angle2(e - d) - angle2(e0 - d0))
        th_c = wrap_angle(angle2(e - c) - angle2(e0 - c0))
        ok = np.all(np.isfinite(e), axis=1) & np.isfinite(qd) & np.isfinite(qs)
        c[~ok] = np.nan
        d[~ok] = np.nan
        return FiveBarState(c=c, d=d, e=e, theta_driver=np.where(ok, qd, np.nan),
                            theta_spring=np.where(ok, qs, np.nan), theta_coupler=np.where(ok, th_c, np.nan),
                            theta_follower=np.where(ok, th_f, np.nan), ok=ok)
