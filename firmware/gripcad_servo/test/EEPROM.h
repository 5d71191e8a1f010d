// Host stand-in for the Arduino EEPROM library (1 KiB, blank = 0xFF). See Arduino.h beside this file.
#pragma once
#include <stdint.h>
struct HostEEPROM {
  uint8_t mem[1024];
  uint8_t read(int i) { return mem[i]; }
  void update(int i, uint8_t v) { mem[i] = v; }
};
extern HostEEPROM EEPROM;
