// Host stand-in for the few Arduino APIs gripcad_servo.ino uses, so the sketch's own code can be compiled
// with the host's g++ and run against the Python simulator (tests/unit/test_hardware_firmware_host.py).
// Not part of the firmware build (the Arduino IDE compiles only the sketch folder and src/).
#pragma once
#include <ctype.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#define F(s) (s)
#define _BV(b) (1u << (b))
#define OUTPUT 1
#define LOW 0
enum { WGM11 = 1, COM1A0 = 6, COM1A1 = 7, CS11 = 1, WGM12 = 3, WGM13 = 4 };

extern uint8_t TCCR1A, TCCR1B;
extern uint16_t ICR1, OCR1A;
extern unsigned long host_millis;
inline unsigned long millis() { return host_millis; }
inline void pinMode(uint8_t, uint8_t) {}
inline void digitalWrite(uint8_t, uint8_t) {}

struct HostSerial {
  unsigned char rx[512];
  int head = 0, tail = 0;
  void begin(unsigned long) {}
  int available() { return tail - head; }
  int read() { return head < tail ? rx[head++] : -1; }
  void print(const char *s) { fputs(s, stdout); }
  void print(char c) { fputc(c, stdout); }
  void print(int v) { printf("%d", v); }
  void print(unsigned int v) { printf("%u", v); }
  void print(long v) { printf("%ld", v); }
  void print(unsigned long v) { printf("%lu", v); }
};
extern HostSerial Serial;
