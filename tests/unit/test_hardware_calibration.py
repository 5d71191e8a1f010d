"""Width -> driver angle -> servo angle -> pulse -> position, against an analytic fake of the Kinematics protocol."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from gripcad.errors import FailureReason, HardwareError
from gripcad.hardware import calibration as C
from gripcad.hardware import protocol as P

Q_MAX = 0.8
G0 = 86.0
G_END = 1.5


@dataclass(frozen=True)
class FakeKinematics:
    """gap(q) = G0 - (G0 - G_END) sin(q)/sin(q_max) (nonlinear, decreasing); servo s = 1.5 q + 0.2 q^2."""

    ok: bool = True
    reason: FailureReason = FailureReason.NONE
    message: str = ""
    q_limits_rad: tuple[float, float] = (0.0, Q_MAX)
    bump: float = 0.0  # > 0 makes the gap non-monotone

    def jaw_gap_mm(self, q):
        q = np.asarray(q, dtype=float)
        return G0 - (G0 - G_END) * np.sin(q) / math.sin(Q_MAX) + self.bump * np.sin(40 * q)

    def servo_from_driver_rad(self, q):
        q = np.asarray(q, dtype=float)
        return 1.5 * q + 0.2 * q**2

    def driver_from_servo_rad(self, s):
        s = np.asarray(s, dtype=float)
        return (-1.5 + np.sqrt(1.5**2 + 0.8 * s)) / 0.4


def analytic_q(w):
    return np.arcsin((G0 - np.asarray(w, dtype=float)) / (G0 - G_END) * math.sin(Q_MAX))


def test_width_inversion_is_exact_on_the_true_curve():
    wm = C.WidthMap(FakeKinematics())
    rng = np.random.default_rng(3)
    q = rng.uniform(0.0, Q_MAX, size=200)
    w = FakeKinematics().jaw_gap_mm(q)
    np.testing.assert_allclose(wm.driver_rad_for_width(w), q, atol=5e-9)
    np.testing.assert_allclose(wm.driver_rad_for_width(w.reshape(20, 10)), q.reshape(20, 10), atol=5e-9)
    assert (wm.open_gap_mm, wm.closed_gap_mm) == (pytest.approx(G0), pytest.approx(G_END))


@pytest.mark.parametrize("open_us,closed_us", [(1000, 2000), (2150, 820)])
def test_pulse_follows_the_servo_angle_not_the_width(open_us, closed_us):
    wm, cal = C.WidthMap(FakeKinematics()), C.PulseCalibration(open_us, closed_us)
    assert C.pulse_for_width(G0, wm, cal) == pytest.approx(open_us, abs=1e-6)
    assert C.pulse_for_width(G_END, wm, cal) == pytest.approx(closed_us, abs=1e-6)
    assert C.pulse_for_width(0.0, wm, cal) == pytest.approx(closed_us, abs=1e-6)  # cannot get closer: q_max
    assert C.position_for_width(G0, wm, cal) == 0 and C.position_for_width(0.0, wm, cal) == 255
    w = np.linspace(G_END, G0, 57)
    s = 1.5 * analytic_q(w) + 0.2 * analytic_q(w) ** 2
    s1 = 1.5 * Q_MAX + 0.2 * Q_MAX**2
    expect = open_us + (closed_us - open_us) * s / s1
    np.testing.assert_allclose(C.pulse_for_width(w, wm, cal), expect, atol=1e-5)
    linear_guess = open_us + (closed_us - open_us) * (G0 - w) / (G0 - G_END)
    assert np.max(np.abs(expect - linear_guess)) > 40  # a linear guess would be off by tens of us


def test_positions_round_trip_within_one_quantisation_step():
    wm, cal = C.WidthMap(FakeKinematics()), C.PulseCalibration(1000, 2000)
    w = np.linspace(G_END, G0, 301)
    pos = C.position_for_width(w, wm, cal)
    assert pos.dtype == np.int64 and np.all(np.diff(pos) <= 0)  # wider = more open = smaller position
    back = C.width_for_position(pos, wm, cal)
    # half a position step in pulse, times the steepest d(width)/d(pulse) of this design
    q = np.linspace(0, Q_MAX, 2001)
    dw_ds = np.abs(np.gradient(FakeKinematics().jaw_gap_mm(q), FakeKinematics().servo_from_driver_rad(q)))
    s1 = 1.5 * Q_MAX + 0.2 * Q_MAX**2
    half_step_mm = 0.5 * s1 / 255 * dw_ds.max()
    assert np.max(np.abs(back - w)) <= half_step_mm * 1.001
    np.testing.assert_allclose(cal.pulse_for_position(pos), 1000 + 1000 * pos / 255)
    assert list(cal.position_for_pulse([900, 1000, 1500, 2000, 2500])) == [0, 0, 128, 255, 255]


def test_invalid_inputs_are_one_line_hardware_errors():
    wm = C.WidthMap(FakeKinematics())
    for bad in (-0.1, G0 + 0.01, float("nan")):
        with pytest.raises(HardwareError, match="outside this design's range"):
            wm.driver_rad_for_width(bad)
    with pytest.raises(HardwareError, match="not monotone"):
        C.WidthMap(FakeKinematics(bump=3.0))
    with pytest.raises(HardwareError, match="no valid kinematics"):
        C.WidthMap(FakeKinematics(ok=False, reason=FailureReason.GEOMETRY_INVALID, message="no loop closure"))
    for o, c in ((500, 2000), (1000, 2500), (1500, 1549)):
        with pytest.raises(HardwareError, match="calibration"):
            C.PulseCalibration(o, c)
    assert C.PulseCalibration(1500, 1550).closed_us == 1550
    assert P.valid_calibration(1500, 1450)
