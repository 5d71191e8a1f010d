"""The gripcad_servo ASCII line protocol (firmware/gripcad_servo/README.md), shared by host and simulator.

One place parses and formats every line, so the host driver, the simulated device and the documentation
cannot drift apart. Lines are ASCII, at most :data:`MAX_LINE` characters, terminated by ``\\n`` (a ``\\r``
before it is ignored). Every command gets exactly one reply line: ``OK <WORD> ...`` or
``ERR <code> <NAME>``. The device prints :func:`format_banner` once after every boot.

Positions are 0..255 (0 = jaws fully open = driver angle 0, 255 = closed = the design's q_max). The
firmware maps a position linearly onto the calibrated pulse range ``open_us .. closed_us``.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass

#: Firmware name in the banner, and the protocol version this host speaks (banner ``proto=``).
FIRMWARE_NAME = "gripcad_servo"
PROTOCOL_VERSION = 1
BAUDRATE = 115200

#: Longest accepted line, terminator excluded. Longer lines are rejected with LINE_TOO_LONG.
MAX_LINE = 40

POSITION_MIN, POSITION_MAX = 0, 255
#: Ramp speed in position units per second (255 = the full stroke in one second).
SPEED_MIN, SPEED_MAX, SPEED_DEFAULT = 1, 1020, 255
#: Hard pulse limits [us] (the Arduino Servo library's range); CAL must stay inside them.
HARD_MIN_US, HARD_MAX_US = 544, 2400
#: Safe defaults used when the EEPROM is blank or corrupt: a sub-range every MG996R clone can reach.
DEFAULT_OPEN_US, DEFAULT_CLOSED_US = 1000, 2000
#: The smallest accepted calibrated stroke |closed_us - open_us| [us].
MIN_SPAN_US = 50


class ErrorCode(enum.IntEnum):
    """Error codes in ``ERR <code> <NAME>`` replies and in STATUS ``err=`` (the last error)."""

    NONE = 0
    UNKNOWN_COMMAND = 1
    BAD_ARGUMENT = 2  # wrong number of arguments, or not a decimal integer
    OUT_OF_RANGE = 3  # a position outside 0..255, or a calibration outside the hard limits / too narrow
    LINE_TOO_LONG = 4
    BAD_CHARACTER = 5  # a byte outside printable ASCII
    EEPROM_WRITE = 6  # the calibration did not read back after writing


class ProtocolError(ValueError):
    """A line that does not parse (raised by the ``parse_*`` functions; the driver maps it to a HardwareError)."""


@dataclass(frozen=True)
class Banner:
    """``READY gripcad_servo 1.0.0 proto=1 cal=eeprom``"""

    version: str
    protocol: int
    calibration_source: str  # "eeprom" or "default" (blank/corrupt EEPROM)


@dataclass(frozen=True)
class Status:
    """Reply to STATUS: ``OK STATUS pos=128 us=1502 target=255 moving=1 attached=1 err=0``."""

    position: int  # current (ramping) position 0..255
    pulse_us: int  # pulse width being sent now [us]
    target: int  # target position 0..255
    moving: bool
    attached: bool  # False after STOP-detach (DETACH) or boot: no pulses, the servo is limp
    error: ErrorCode  # the last error (NONE after any successful command other than STATUS)


@dataclass(frozen=True)
class CalibrationReply:
    """Reply to CAL: ``OK CAL open_us=1000 closed_us=2000 src=eeprom``."""

    open_us: int
    closed_us: int
    source: str


@dataclass(frozen=True)
class Command:
    """A parsed command line: ``name`` upper-case, ``args`` the integer arguments."""

    name: str
    args: tuple[int, ...]


@dataclass(frozen=True)
class ErrorReply:
    code: ErrorCode


#: command -> allowed argument counts
COMMANDS: dict[str, tuple[int, ...]] = {
    "PING": (0,),
    "MOVE": (1, 2),  # MOVE <pos> [<speed>]
    "STATUS": (0,),
    "STOP": (0,),  # hold where it is now
    "DETACH": (0,),  # stop and stop sending pulses
    "CAL": (0, 2),  # CAL -> report; CAL <open_us> <closed_us> -> store in EEPROM
}

_INT = re.compile(r"^[0-9]{1,5}$")
_BANNER = re.compile(r"^READY (\S+) (\d+\.\d+\.\d+) proto=(\d+) cal=(eeprom|default)$")
_STATUS = re.compile(r"^OK STATUS pos=(\d+) us=(\d+) target=(\d+) moving=([01]) attached=([01]) err=(\d+)$")
_CAL = re.compile(r"^OK CAL open_us=(\d+) closed_us=(\d+) src=(eeprom|default)$")
_ERR = re.compile(r"^ERR (\d+) ([A-Z_]+)$")


def check_line(raw: bytes) -> ErrorCode:
    """Byte-level validation of one received line (terminator stripped): NONE, LINE_TOO_LONG or BAD_CHARACTER."""
    if len(raw) > MAX_LINE:
        return ErrorCode.LINE_TOO_LONG
    if any(b < 0x20 or b > 0x7E for b in raw):
        return ErrorCode.BAD_CHARACTER
    return ErrorCode.NONE


def parse_command(raw: bytes) -> Command | ErrorReply | None:
    """Parse one received line (device side, terminator and a trailing ``\r`` stripped).

    Never raises: a malformed line gives an :class:`ErrorReply` and the device does not act on it;
    a blank line (only spaces) gives None and gets no reply.
    """
    err = check_line(raw)
    if err:
        return ErrorReply(err)
    words = raw.decode("ascii").split()
    if not words:
        return None
    name = words[0].upper()
    if name not in COMMANDS:
        return ErrorReply(ErrorCode.UNKNOWN_COMMAND)
    if len(words) - 1 not in COMMANDS[name]:
        return ErrorReply(ErrorCode.BAD_ARGUMENT)
    if not all(_INT.match(w) for w in words[1:]):
        return ErrorReply(ErrorCode.BAD_ARGUMENT)
    return Command(name, tuple(int(w) for w in words[1:]))


def format_command(name: str, *args: int) -> str:
    """The command line the host sends (no terminator)."""
    name = name.upper()
    if name not in COMMANDS or len(args) not in COMMANDS[name]:
        raise ValueError(f"bad command {name} {args}")
    return " ".join([name, *(str(int(a)) for a in args)])


def format_banner(version: str, calibration_source: str) -> str:
    return f"READY {FIRMWARE_NAME} {version} proto={PROTOCOL_VERSION} cal={calibration_source}"


def format_ok(word: str, *fields: str) -> str:
    return " ".join(["OK", word, *fields])


def format_error(code: ErrorCode) -> str:
    return f"ERR {int(code)} {code.name}"


def format_status(s: Status) -> str:
    return (f"OK STATUS pos={s.position} us={s.pulse_us} target={s.target} moving={int(s.moving)} "
            f"attached={int(s.attached)} err={int(s.error)}")


def format_calibration(c: CalibrationReply) -> str:
    return f"OK CAL open_us={c.open_us} closed_us={c.closed_us} src={c.source}"


def is_banner(line: str) -> bool:
    return line.startswith("READY ")


def parse_banner(line: str) -> Banner:
    m = _BANNER.match(line)
    if not m or m.group(1) != FIRMWARE_NAME:
        raise ProtocolError(f"not a {FIRMWARE_NAME} banner: {line!r}")
    return Banner(m.group(2), int(m.group(3)), m.group(4))


def parse_error(line: str) -> ErrorReply | None:
    """``ERR <code> <NAME>`` -> ErrorReply; None if the line is not an error reply."""
    m = _ERR.match(line)
    if not m:
        return None
    try:
        code = ErrorCode(int(m.group(1)))
    except ValueError as exc:
        raise ProtocolError(f"unknown error code in {line!r}") from exc
    if code.name != m.group(2):
        raise ProtocolError(f"error name does not match its code: {line!r}")
    return ErrorReply(code)


def parse_ok(line: str, word: str) -> str:
    """Check that ``line`` is ``OK <word> ...``; return the rest (possibly empty)."""
    head = f"OK {word}"
    if line == head:
        return ""
    if line.startswith(head + " "):
        return line[len(head) + 1:]
    raise ProtocolError(f"expected {head!r}, got {line!r}")


def parse_status(line: str) -> Status:
    m = _STATUS.match(line)
    if not m:
        raise ProtocolError(f"not a STATUS reply: {line!r}")
    pos, us, target, moving, attached, err = m.groups()
    try:
        code = ErrorCode(int(err))
    except ValueError as exc:
        raise ProtocolError(f"unknown error code in {line!r}") from exc
    return Status(int(pos), int(us), int(target), moving == "1", attached == "1", code)


def parse_calibration(line: str) -> CalibrationReply:
    m = _CAL.match(line)
    if not m:
        raise ProtocolError(f"not a CAL reply: {line!r}")
    return CalibrationReply(int(m.group(1)), int(m.group(2)), m.group(3))


def valid_calibration(open_us: int, closed_us: int) -> bool:
    """The rule CAL applies: both inside the hard limits and at least MIN_SPAN_US apart (either direction)."""
    return (HARD_MIN_US <= open_us <= HARD_MAX_US and HARD_MIN_US <= closed_us <= HARD_MAX_US
            and abs(closed_us - open_us) >= MIN_SPAN_US)


def pulse_for_position(position_milli: int, open_us: int, closed_us: int) -> int:
    """Pulse [us] for a position given in 1/1000 units (0..255000), exactly as the firmware computes it
    (integer arithmetic, truncating toward zero)."""
    num = (closed_us - open_us) * position_milli
    den = POSITION_MAX * 1000
    return open_us + (num // den if num >= 0 else -((-num) // den))
