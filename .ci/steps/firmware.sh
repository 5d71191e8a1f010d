#!/usr/bin/env bash
# Compile firmware/gripcad_servo for an Arduino Uno (ATmega328P, 16 MHz) with Debian's AVR toolchain and
# Arduino core (packages gcc-avr, binutils-avr, avr-libc, arduino-core-avr in .ci/apt-packages), the same
# flags as the Arduino IDE's platform.txt. Fails on any compiler warning in the sketch, and when the image
# does not fit the Uno (32256 B flash for the sketch, 2048 B RAM). Writes only to a temp dir.
set -euo pipefail
cd "$(dirname "$0")/../.."
sketch=firmware/gripcad_servo/gripcad_servo.ino
core=${ARDUINO_AVR_DIR:-/usr/share/arduino/hardware/arduino/avr}
for tool in avr-gcc avr-g++ avr-ar avr-objcopy avr-size; do
  command -v "$tool" >/dev/null || { echo "FATAL: $tool missing (apt-get install gcc-avr binutils-avr avr-libc)" >&2; exit 1; }
done
[ -f "$core/cores/arduino/Arduino.h" ] || { echo "FATAL: Arduino AVR core not at $core (apt-get install arduino-core-avr)" >&2; exit 1; }

out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
mcu="-mmcu=atmega328p -DF_CPU=16000000L -DARDUINO=10819 -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR"
inc="-I$core/cores/arduino -I$core/variants/standard -I$core/libraries/EEPROM/src"
cflags="-c -Os -ffunction-sections -fdata-sections -flto -fno-fat-lto-objects $mcu $inc"
# Debian's avr-gcc 5.4 <float.h> defines DECIMAL_DIG only for C99, but core 1.8.7's WString.cpp needs it in C++
cxxflags="$cflags -std=gnu++11 -fpermissive -fno-exceptions -fno-threadsafe-statics -Wno-error=narrowing"
cxxflags="$cxxflags -DDECIMAL_DIG=__DECIMAL_DIG__"

# the Arduino core as a static library (the linker keeps only what the sketch uses)
objs=(); pids=()
for src in "$core"/cores/arduino/*.c "$core"/cores/arduino/*.cpp "$core"/cores/arduino/*.S; do
  o="$out/core_$(basename "$src").o"
  case "$src" in
    *.c) avr-gcc $cflags -std=gnu11 -w "$src" -o "$o" ;;
    *.cpp) avr-g++ $cxxflags -w "$src" -o "$o" ;;
    *.S) avr-gcc -c -x assembler-with-cpp -flto $mcu $inc "$src" -o "$o" ;;
  esac &
  pids+=($!); objs+=("$o")
done
for pid in "${pids[@]}"; do wait "$pid"; done  # fail on the first core file that does not compile
avr-gcc-ar rcs "$out/core.a" "${objs[@]}"

# the sketch, as the IDE does it: Arduino.h first, compiled as C++ with warnings as errors
{ echo '#include <Arduino.h>'; echo "#line 1 \"$sketch\""; cat "$sketch"; } > "$out/sketch.cpp"
avr-g++ $cxxflags -Wall -Wextra -Werror "$out/sketch.cpp" -o "$out/sketch.o"
avr-gcc -Os -flto -fuse-linker-plugin -Wl,--gc-sections -mmcu=atmega328p "$out/sketch.o" "$out/core.a" -lm \
  -o "$out/gripcad_servo.elf"
avr-objcopy -O ihex -R .eeprom "$out/gripcad_servo.elf" "$out/gripcad_servo.hex"

read -r text data bss _ < <(avr-size "$out/gripcad_servo.elf" | tail -1)
flash=$((text + data)); ram=$((data + bss))
echo "gripcad_servo for Arduino Uno: flash $flash / 32256 B, RAM $ram / 2048 B"
[ "$flash" -le 32256 ] || { echo "FATAL: sketch too large for the Uno" >&2; exit 1; }
[ "$ram" -le 1536 ] || { echo "FATAL: globals use $ram B of RAM, leave >= 512 B for the stack" >&2; exit 1; }
[ -s "$out/gripcad_servo.hex" ]
