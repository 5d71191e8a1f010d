"""Drive the printed gripper: serial host driver, simulated device, width <-> pulse calibration.

``from gripcad.hardware import Gripper``; the protocol is documented in firmware/gripcad_servo/README.md.
"""

from gripcad.hardware.driver import (
    DeviceRejectedError,
    DeviceResetError,
    DisconnectedError,
    FirmwareMismatchError,
    GarbledReplyError,
    Gripper,
    MotionTimeoutError,
    MoveResult,
    NoBannerError,
    PortNotFoundError,
    ReplyTimeoutError,
)

__all__ = ["Gripper", "MoveResult", "PortNotFoundError", "NoBannerError", "FirmwareMismatchError",
           "ReplyTimeoutError", "GarbledReplyError", "DeviceResetError", "DisconnectedError",
           "DeviceRejectedError", "MotionTimeoutError"]
