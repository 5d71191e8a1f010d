"""The gripcad_servo line protocol and the simulated device's state machine (no serial port involved)."""

from __future__ import annotations

import pytest

from gripcad.hardware import protocol as P
from gripcad.hardware.simulator import (
    EEPROM_SIZE,
    Faults,
    SimulatedServo,
    VirtualClock,
    eeprom_record,
    read_eeprom_record,
)


def send(dev: SimulatedServo, line: str | bytes) -> str:
    raw = line.encode() if isinstance(line, str) else line
    out, rebooted = dev.handle(raw)
    assert not rebooted
    assert out.endswith(b"\n") and out.count(b"\n") == 1, out
    return out[:-1].decode()


def test_round_trip_of_every_reply_format():
    st = P.Status(position=17, pulse_us=1066, target=200, moving=True, attached=True,
                  error=P.ErrorCode.LINE_TOO_LONG)
    assert P.parse_status(P.format_status(st)) == st
    cal = P.CalibrationReply(900, 2100, "eeprom")
    assert P.parse_calibration(P.format_calibration(cal)) == cal
    b = P.parse_banner(P.format_banner("1.2.3", "default"))
    assert b == P.Banner("1.2.3", P.PROTOCOL_VERSION, "default")
    for code in P.ErrorCode:
        assert P.parse_error(P.format_error(code)) == P.ErrorReply(code)
    assert P.parse_error("OK PONG") is None
    with pytest.raises(P.ProtocolError):
        P.parse_error("ERR 3 BAD_ARGUMENT")  # name does not match the code
    with pytest.raises(P.ProtocolError):
        P.parse_status("OK STATUS pos=1 us=2")
    with pytest.raises(P.ProtocolError):
        P.parse_banner("READY other_fw 1.0.0 proto=1 cal=eeprom")
    assert P.parse_ok("OK MOVE target=3 speed=9", "MOVE") == "target=3 speed=9"
    with pytest.raises(P.ProtocolError):
        P.parse_ok("OK MOVED", "MOVE")


def test_parse_command_accepts_exactly_the_documented_forms():
    assert P.parse_command(b"move 12 300") == P.Command("MOVE", (12, 300))
    assert P.parse_command(b"  PING  ") == P.Command("PING", ())
    assert P.parse_command(b"CAL") == P.Command("CAL", ())
    assert P.parse_command(b"   ") is None
    E = P.ErrorCode
    cases = {b"FOO": E.UNKNOWN_COMMAND, b"MOVE": E.BAD_ARGUMENT, b"MOVE 1 2 3": E.BAD_ARGUMENT,
             b"MOVE -1": E.BAD_ARGUMENT, b"MOVE 1.5": E.BAD_ARGUMENT, b"MOVE 123456": E.BAD_ARGUMENT,
             b"CAL 1000": E.BAD_ARGUMENT, b"PING 1": E.BAD_ARGUMENT, b"M" * (P.MAX_LINE + 1): E.LINE_TOO_LONG,
             b"MO\xffVE 3": E.BAD_CHARACTER, b"MOVE\x003": E.BAD_CHARACTER}
    for raw, code in cases.items():
        assert P.parse_command(raw) == P.ErrorReply(code), raw
    assert P.format_command("move", 3, 40) == "MOVE 3 40"
    with pytest.raises(ValueError):
        P.format_command("MOVE")


def test_pulse_for_position_matches_the_firmware_integer_formula():
    # C: open + (closed - open) * m / 255000 with truncation toward zero, for both horn directions
    for open_us, closed_us in ((1000, 2000), (2100, 900), (544, 2400)):
        for m in (0, 1, 999, 127500, 254999, 255000):
            num = (closed_us - open_us) * m
            expect = open_us + int(num / 255000)
            assert P.pulse_for_position(m, open_us, closed_us) == expect
        assert P.pulse_for_position(0, open_us, closed_us) == open_us
        assert P.pulse_for_position(255000, open_us, closed_us) == closed_us


def test_eeprom_record_layout_and_safe_defaults():
    rec = eeprom_record(1000, 2000)
    # 'G' 'C' layout=1, 1000 = 0x03E8 LE, 2000 = 0x07D0 LE, checksum = 0xFF - sum mod 256
    body = bytes([0x47, 0x43, 0x01, 0xE8, 0x03, 0xD0, 0x07])
    assert rec == body + bytes([0xFF - (sum(body) & 0xFF)])
    assert read_eeprom_record(rec) == (1000, 2000)
    assert read_eeprom_record(b"\xff" * 8) is None  # blank
    for i in range(8):  # any single corrupted byte falls back to the defaults
        bad = bytearray(rec)
        bad[i] ^= 0x10
        assert read_eeprom_record(bytes(bad)) is None, i
    assert read_eeprom_record(eeprom_record(100, 2000)) is None  # checksum fine, values unsafe

    dev = SimulatedServo()
    assert (dev.open_us, dev.closed_us, dev.cal_source) == (P.DEFAULT_OPEN_US, P.DEFAULT_CLOSED_US, "default")
    assert send(dev, "CAL 900 2100") == "OK CAL open_us=900 closed_us=2100 src=eeprom"
    banner = dev.boot()
    assert banner == b"READY gripcad_servo 1.0.0 proto=1 cal=eeprom\n"
    assert (dev.open_us, dev.closed_us) == (900, 2100)
    assert len(dev.eeprom) == EEPROM_SIZE


def test_ramp_progresses_at_the_commanded_speed_on_the_virtual_clock():
    clock = VirtualClock()
    dev = SimulatedServo(clock=clock)
    assert send(dev, "MOVE 255 200") == "OK MOVE target=255 speed=200"
    t, positions = 0, []
    while dev.moving:
        clock.advance(7)
        t += 7
        st = dev.status()
        positions.append(st.position)
        assert dev.position_milli == min(200 * t, 255000)  # 200 positions/s = 200 milli-positions/ms
        assert st.pulse_us == P.pulse_for_position(min(200 * t, 255000), 1000, 2000)
    assert t == 1281  # 255 / 200 s = 1275 ms, reached on the first 7 ms tick past it
    assert positions == sorted(positions) and positions[-1] == 255
    # and back down, clamped speed, symmetric
    assert send(dev, "MOVE 0 5000") == f"OK MOVE target=0 speed={P.SPEED_MAX}"
    clock.advance(100)
    assert dev.position_milli == 255000 - P.SPEED_MAX * 100
    assert send(dev, "STOP") == "OK STOP pos=153"
    clock.advance(1000)
    assert dev.position_milli == 153000 and not dev.moving
    assert send(dev, "MOVE 160 0").endswith(f"speed={P.SPEED_MIN}")


def test_malformed_lines_are_rejected_and_nothing_moves():
    clock = VirtualClock()
    dev = SimulatedServo(clock=clock)
    send(dev, "MOVE 100 1000")
    clock.advance(1000)
    assert not dev.moving and dev.status().position == 100
    bad = {"MOVE 256": 3, "MOVE abc": 2, "MOVE": 2, "JUMP 3": 1, "X" * 41: 4, b"MOVE \xf83": 5,
           "CAL 100 2000": 3, "CAL 1500 1520": 3, "CAL 1000 2401": 3, "CAL 1 2 3": 2}
    for line, code in bad.items():
        reply = send(dev, line)
        assert reply == P.format_error(P.ErrorCode(code)), line
        st = dev.status()
        assert (st.position, st.target, st.moving, st.error) == (100, 100, False, P.ErrorCode(code))
        assert (dev.open_us, dev.closed_us) == (1000, 2000)
    assert dev.handle(b"")[0] == b"" and dev.handle(b"\r")[0] == b""
    assert send(dev, "PING\r") == "OK PONG"
    assert dev.status().error == P.ErrorCode.NONE  # a good command clears the last error
    assert send(dev, "DETACH") == "OK DETACH" and not dev.status().attached


def test_faults_are_one_shot_or_persistent_as_configured():
    dev = SimulatedServo(faults=Faults(drop_replies=1, garble_replies=0))
    assert dev.handle(b"PING") == (b"", False)
    assert send(dev, "PING") == "OK PONG"
    dev.inject(Faults(garble_replies=2))
    for _ in range(2):
        out, _ = dev.handle(b"PING")
        assert out.endswith(b"\n") and any(b > 0x7E or b < 0x20 for b in out[:-1])
    assert send(dev, "PING") == "OK PONG"
    dev.inject(Faults(reset_on="MOVE"))
    boots = dev.boots
    out, rebooted = dev.handle(b"MOVE 30")
    assert rebooted and out.startswith(b"READY ") and dev.boots == boots + 1
    assert not dev.moving and not dev.attached
    assert send(dev, "MOVE 30").startswith("OK MOVE")  # one-shot
    dev.inject(Faults(no_banner=True))
    assert dev.boot() is None


def test_readme_documents_exactly_the_protocol():
    """The firmware README's examples, command table and error table agree with protocol.py."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "firmware" / "gripcad_servo" / "README.md").read_text()
    block = text.split("Examples (`>` host, `<` board):", 1)[1].split("```")[1]
    sent = [ln[2:] for ln in block.splitlines() if ln.startswith("> ")]
    got = [ln[2:] for ln in block.splitlines() if ln.startswith("< ")]
    assert len(sent) >= 8 and len(got) == len(sent) + 1
    P.parse_banner(got[0])
    for cmd, reply in zip(sent, got[1:], strict=True):
        parsed = P.parse_command(cmd.encode())
        assert isinstance(parsed, P.Command), cmd
        if reply.startswith("ERR"):
            assert P.parse_error(reply) is not None
        elif parsed.name == "STATUS":
            st = P.parse_status(reply)
            assert st.pulse_us == P.pulse_for_position(st.position * 1000, 1000, 2000)
        elif parsed.name == "CAL":
            assert P.parse_calibration(reply) == P.CalibrationReply(*parsed.args, "eeprom")
        else:
            P.parse_ok(reply, parsed.name if parsed.name != "PING" else "PONG")
    table = {m.group(1) for m in re.finditer(r"^\| `([A-Z]+)[ `]", text, re.M)}
    assert table == set(P.COMMANDS)
    codes = {int(m.group(1)): m.group(2) for m in re.finditer(r"^\|\s*(\d+) \| `([A-Z_]+)` \|", text, re.M)}
    assert codes == {int(c): c.name for c in P.ErrorCode}
    assert f"at most **{P.MAX_LINE} characters**" in text
    assert f"{P.HARD_MIN_US}-{P.HARD_MAX_US} us" in text
