"""The firmware's own C++ (gripcad_servo.ino), compiled for the host, against the Python simulator.

The sketch is built with g++ and a stand-in for the few Arduino APIs it uses (firmware/gripcad_servo/test/),
then fed the same random script of command lines, raw noise and clock steps as SimulatedServo. Every reply,
every STATUS field and the Timer1 pulse register must agree byte for byte: the simulator the host tests run
against IS the firmware's behaviour.
"""

from __future__ import annotations

import random
import shutil
import subprocess
from pathlib import Path

import pytest

from gripcad.hardware import protocol as P
from gripcad.hardware.simulator import SimulatedServo, VirtualClock, eeprom_record

FW = Path(__file__).resolve().parents[2] / "firmware" / "gripcad_servo"


@pytest.fixture(scope="module")
def firmware_host(tmp_path_factory) -> Path:
    gxx = shutil.which("g++")
    assert gxx, "g++ is needed to run the firmware on the host (apt-get install g++)"
    out = tmp_path_factory.mktemp("fwhost")
    src = out / "sketch.cpp"
    src.write_text("#include <Arduino.h>\n" + f'#line 1 "{FW / "gripcad_servo.ino"}"\n'
                   + (FW / "gripcad_servo.ino").read_text())
    exe = out / "gripcad_servo_host"
    subprocess.run([gxx, "-std=gnu++11", "-O1", "-Wall", "-Wextra", "-Werror", f"-I{FW / 'test'}", str(src),
                    str(FW / "test" / "host_main.cpp"), "-o", str(exe)], check=True, capture_output=True)
    return exe


def _script(seed: int, n: int = 300) -> list[bytes]:
    rng = random.Random(seed)
    fixed = [b"FOO", b"MOVE 256", b"MOVE -3", b"MOVE 1 2 3", b"X" * 41, b"X" * 40, b"\xff\xfe", b"MO\x00VE 3",
             b"   ", b"MOVE 99999", b"MOVE 123456", b"CAL 1 2 3 4", b"PING 1 2 3 4 5", b"MOVE\t5", b"move 0012",
             b"CAL 65536 2000", b"CAL", b"STATUS\r", b"DETACH", b"STOP", b"PING", b"A" * 39 + b"\r",
             b"MOVE 7 " + b"9" * 40]
    items: list[bytes] = []
    t = 0
    for _ in range(n):
        r = rng.random()
        if r < 0.25:
            t += rng.randint(0, 400)
            items.append(f"@{t}".encode())
        elif r < 0.35:
            items.append(b"@P")
        elif r < 0.55:
            items.append(b"STATUS")
        elif r < 0.75:
            p = rng.randint(0, 255)
            items.append(f"MOVE {p} {rng.randint(0, 1500)}".encode() if rng.random() < 0.7 else f"MOVE {p}".encode())
        elif r < 0.82:
            items.append(f"CAL {rng.randint(400, 2500)} {rng.randint(400, 2500)}".encode())
        else:
            items.append(rng.choice(fixed))
    return items


def _simulate(items: list[bytes], eeprom: bytes | None) -> list[str]:
    clock = VirtualClock()
    dev = SimulatedServo(clock=clock, eeprom=eeprom)
    out = [dev.boot().decode().rstrip("\n")]
    for it in items:
        if it == b"@P":
            st = dev.status()
            out.append(f"PULSE {st.pulse_us} 1" if st.attached else "PULSE - 0")
        elif it.startswith(b"@"):
            clock.t_ms = int(it[1:])
        else:
            reply, rebooted = dev.handle(it)
            assert not rebooted
            out.extend(reply.decode().splitlines())
    return out


def _run_firmware(exe: Path, items: list[bytes], eeprom: bytes | None) -> list[str]:
    args = [str(exe)] + ([eeprom.hex()] if eeprom is not None else [])
    res = subprocess.run(args, input=b"".join(i + b"\n" for i in items), capture_output=True, check=True,
                         timeout=60)
    lines = res.stdout.decode("ascii").splitlines()
    # the pulse register is only meaningful while OC1A is connected
    return ["PULSE - 0" if ln.startswith("PULSE ") and ln.endswith(" 0") else ln for ln in lines]


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_firmware_and_simulator_agree_line_for_line(firmware_host, seed):
    eeprom = None if seed != 3 else eeprom_record(2100, 950) + b"\xff" * 8
    items = _script(seed)
    want = _simulate(items, eeprom)
    got = _run_firmware(firmware_host, items, eeprom)
    assert got == want
    # the script exercised what it is meant to: ramps in flight, every error code but EEPROM_WRITE
    assert any("moving=1" in ln for ln in want) and any(ln.startswith("PULSE 1") for ln in want)
    seen = {ln.split()[2] for ln in want if ln.startswith("ERR ")}
    assert seen == {c.name for c in P.ErrorCode} - {"NONE", "EEPROM_WRITE"}


def test_firmware_boots_with_safe_defaults_on_a_corrupt_eeprom(firmware_host):
    bad = bytearray(eeprom_record(900, 2100))
    bad[4] ^= 1  # flips a bit of open_us: the checksum no longer matches
    got = _run_firmware(firmware_host, [b"CAL"], bytes(bad))
    assert got == ["READY gripcad_servo 1.0.0 proto=1 cal=default", "OK CAL open_us=1000 closed_us=2000 src=default"]
    got = _run_firmware(firmware_host, [b"CAL"], eeprom_record(900, 2100))
    assert got[1] == "OK CAL open_us=900 closed_us=2100 src=eeprom"
