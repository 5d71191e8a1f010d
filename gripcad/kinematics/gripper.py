"""Protocol helpers shared by every template's ``Kinematics`` (docs/ARCHITECTURE.md, "Templates")."""

from __future__ import annotations

import numpy as np


class GripperKinematicsMixin:
    """``assembly_poses`` from the template's ``finger_poses`` and ``static_poses`` (both fingers + fixed parts)."""

    def assembly_poses(self, q_driver_rad, q_spring_rad=None) -> dict[str, np.ndarray]:
        """Poses (m, 4, 4) of every instance; ``q_spring_rad`` None means parallel mode (q_spring = q_driver)."""
        qd = np.atleast_1d(np.asarray(q_driver_rad, dtype=np.float64))
        qs = qd if q_spring_rad is None else q_spring_rad
        out: dict[str, np.ndarray] = {}
        for finger in self.fingers:
            out.update(self.finger_poses(finger, qd, qs))
        m = next(iter(out.values())).shape[0]
        for k, v in self.static_poses().items():
            out[k] = np.broadcast_to(v, (m, 4, 4)).copy()
        return out
