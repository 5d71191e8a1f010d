// gripcad_servo: drives the printed gripper's MG996R from an Arduino Uno over an ASCII line protocol.
//
// Protocol, wiring and EEPROM layout: README.md beside this file. The host side (gripcad.hardware.protocol)
// and the simulator (gripcad.hardware.simulator) implement the same rules; keep the three in step.
//
// The servo pulse comes from Timer1 in hardware (fast PWM on OC1A = pin 9, 0.5 us resolution, 50 Hz), so
// it needs no Servo library and has no jitter from interrupts. Everything else is a non-blocking loop on
// millis(): the position ramps toward its target at the requested speed while commands keep arriving.

#include <Arduino.h>
#include <EEPROM.h>
#include <ctype.h>
#include <string.h>

#define FIRMWARE_VERSION "1.0.0"
#define PROTOCOL_VERSION 1

// Limits, identical to gripcad/hardware/protocol.py.
const uint8_t MAX_LINE = 40;          // longest accepted line, terminator excluded
const uint16_t HARD_MIN_US = 544;     // Arduino Servo library range: CAL must stay inside it
const uint16_t HARD_MAX_US = 2400;
const uint16_t DEFAULT_OPEN_US = 1000;  // blank/corrupt EEPROM: a sub-range every MG996R clone reaches
const uint16_t DEFAULT_CLOSED_US = 2000;
const uint16_t MIN_SPAN_US = 50;
const uint16_t SPEED_MIN = 1, SPEED_MAX = 1020, SPEED_DEFAULT = 255;  // positions per second
const int32_t FULL_M = 255000L;       // position 255 in 1/1000 units

enum ErrorCode : uint8_t {
  ERR_NONE = 0,
  ERR_UNKNOWN_COMMAND = 1,
  ERR_BAD_ARGUMENT = 2,
  ERR_OUT_OF_RANGE = 3,
  ERR_LINE_TOO_LONG = 4,
  ERR_BAD_CHARACTER = 5,
  ERR_EEPROM_WRITE = 6,
};

const char *const ERROR_NAMES[] = {"NONE", "UNKNOWN_COMMAND", "BAD_ARGUMENT", "OUT_OF_RANGE",
                                   "LINE_TOO_LONG", "BAD_CHARACTER", "EEPROM_WRITE"};

// EEPROM record at address 0: 'G' 'C' layout open_lo open_hi closed_lo closed_hi checksum
const uint8_t EE_MAGIC0 = 'G', EE_MAGIC1 = 'C', EE_LAYOUT = 1, EE_RECORD = 8;

const uint8_t SERVO_PIN = 9;  // OC1A

uint16_t openUs = DEFAULT_OPEN_US, closedUs = DEFAULT_CLOSED_US;
bool calFromEeprom = false;
int32_t posM = 0;      // current position, 1/1000 units (0..255000); assumed open after boot
int32_t targetM = 0;
uint16_t speed = SPEED_DEFAULT;
bool moving = false;
bool attached = false;
uint8_t lastError = ERR_NONE;
unsigned long lastMs = 0;

char line[MAX_LINE + 2];  // room for a trailing '\r' and the NUL
uint8_t lineLen = 0;
bool lineTooLong = false;
bool lineBadChar = false;

bool validCalibration(uint16_t o, uint16_t c) {
  uint16_t span = o > c ? o - c : c - o;
  return o >= HARD_MIN_US && o <= HARD_MAX_US && c >= HARD_MIN_US && c <= HARD_MAX_US && span >= MIN_SPAN_US;
}

uint8_t recordChecksum(const uint8_t *rec) {
  uint8_t sum = 0;
  for (uint8_t i = 0; i < EE_RECORD - 1; i++) sum += rec[i];
  return 0xFF - sum;
}

bool readCalibration(uint16_t *o, uint16_t *c) {
  uint8_t rec[EE_RECORD];
  for (uint8_t i = 0; i < EE_RECORD; i++) rec[i] = EEPROM.read(i);
  if (rec[0] != EE_MAGIC0 || rec[1] != EE_MAGIC1 || rec[2] != EE_LAYOUT) return false;
  if (rec[7] != recordChecksum(rec)) return false;
  uint16_t ro = rec[3] | ((uint16_t)rec[4] << 8);
  uint16_t rc = rec[5] | ((uint16_t)rec[6] << 8);
  if (!validCalibration(ro, rc)) return false;
  *o = ro;
  *c = rc;
  return true;
}

bool writeCalibration(uint16_t o, uint16_t c) {
  uint8_t rec[EE_RECORD] = {EE_MAGIC0, EE_MAGIC1, EE_LAYOUT, (uint8_t)(o & 0xFF), (uint8_t)(o >> 8),
                            (uint8_t)(c & 0xFF), (uint8_t)(c >> 8), 0};
  rec[7] = recordChecksum(rec);
  for (uint8_t i = 0; i < EE_RECORD; i++) EEPROM.update(i, rec[i]);  // update: no wear on equal bytes
  uint16_t ro, rc;
  return readCalibration(&ro, &rc) && ro == o && rc == c;
}

// Pulse for a position in 1/1000 units, exactly as protocol.pulse_for_position (truncation toward zero).
uint16_t pulseFor(int32_t m) {
  return (uint16_t)((int32_t)openUs + ((int32_t)closedUs - (int32_t)openUs) * m / FULL_M);
}

void writePulse() {
  uint16_t us = pulseFor(posM);
  uint16_t lo = openUs < closedUs ? openUs : closedUs;
  uint16_t hi = openUs < closedUs ? closedUs : openUs;
  if (us < lo) us = lo;  // clamp every output to the calibrated limits
  if (us > hi) us = hi;
  OCR1A = us * 2;  // 0.5 us ticks
}

void attachServo() {
  if (attached) return;
  writePulse();
  pinMode(SERVO_PIN, OUTPUT);
  TCCR1A |= _BV(COM1A1);  // connect OC1A: pulses start at the next period
  attached = true;
}

void detachServo() {
  TCCR1A &= ~(_BV(COM1A1) | _BV(COM1A0));
  digitalWrite(SERVO_PIN, LOW);
  attached = false;
}

void setupTimer1() {
  // fast PWM, TOP = ICR1 (mode 14), prescaler 8: 16 MHz / 8 = 2 MHz = 0.5 us per tick, 40000 ticks = 20 ms
  TCCR1A = _BV(WGM11);
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
  ICR1 = 39999;
  OCR1A = DEFAULT_OPEN_US * 2;
}

void reply(const char *s) {
  Serial.print(s);
  Serial.print('\n');
}

void replyError(uint8_t code) {
  lastError = code;
  Serial.print(F("ERR "));
  Serial.print(code);
  Serial.print(' ');
  Serial.print(ERROR_NAMES[code]);
  Serial.print('\n');
}

void replyCalibration() {
  Serial.print(F("OK CAL open_us="));
  Serial.print(openUs);
  Serial.print(F(" closed_us="));
  Serial.print(closedUs);
  Serial.print(calFromEeprom ? F(" src=eeprom\n") : F(" src=default\n"));
}

int32_t roundedPos() { return (posM + 500) / 1000; }

void replyStatus() {
  Serial.print(F("OK STATUS pos="));
  Serial.print(roundedPos());
  Serial.print(F(" us="));
  Serial.print(pulseFor(posM));
  Serial.print(F(" target="));
  Serial.print(targetM / 1000);
  Serial.print(F(" moving="));
  Serial.print(moving ? 1 : 0);
  Serial.print(F(" attached="));
  Serial.print(attached ? 1 : 0);
  Serial.print(F(" err="));
  Serial.print(lastError);
  Serial.print('\n');
}

// Parse a decimal integer of 1..5 digits; false for anything else.
bool parseInt(const char *s, int32_t *out) {
  uint8_t n = 0;
  int32_t v = 0;
  for (; s[n]; n++) {
    if (s[n] < '0' || s[n] > '9' || n >= 5) return false;
    v = v * 10 + (s[n] - '0');
  }
  if (n == 0) return false;
  *out = v;
  return true;
}

void ramp() {
  unsigned long now = millis();
  unsigned long dt = now - lastMs;  // wraps correctly after 49 days
  lastMs = now;
  if (!moving || dt == 0) return;
  int32_t step = (int32_t)speed * (int32_t)dt;
  int32_t delta = targetM - posM;
  if (delta <= step && -delta <= step) {
    posM = targetM;
    moving = false;
  } else {
    posM += delta > 0 ? step : -step;
  }
  if (attached) writePulse();
}

void handleLine() {
  if (lineLen > 0 && line[lineLen - 1] == '\r') line[--lineLen] = 0;  // accept "\r\n" line ends
  if (lineTooLong || lineLen > MAX_LINE) { replyError(ERR_LINE_TOO_LONG); return; }
  for (uint8_t i = 0; i < lineLen; i++) {
    if (line[i] < 0x20 || line[i] > 0x7E) lineBadChar = true;
  }
  if (lineBadChar) { replyError(ERR_BAD_CHARACTER); return; }
  // split into at most 3 words; a 4th word is BAD_ARGUMENT for every command
  char *words[4];
  uint8_t n = 0;
  char *p = line;
  while (*p) {
    while (*p == ' ') *p++ = 0;
    if (!*p) break;
    if (n == 4) { replyError(ERR_BAD_ARGUMENT); return; }
    words[n++] = p;
    while (*p && *p != ' ') p++;
  }
  if (n == 0) return;  // empty lines are ignored (no reply)
  for (char *c = words[0]; *c; c++) *c = toupper(*c);
  uint8_t nargs = n - 1;
  int32_t a[3] = {0, 0, 0};
  const char *cmd = words[0];
  bool known = !strcmp(cmd, "PING") || !strcmp(cmd, "MOVE") || !strcmp(cmd, "STATUS") ||
               !strcmp(cmd, "STOP") || !strcmp(cmd, "DETACH") || !strcmp(cmd, "CAL");
  if (!known) { replyError(ERR_UNKNOWN_COMMAND); return; }
  bool countOk = (!strcmp(cmd, "MOVE") && (nargs == 1 || nargs == 2)) ||
                 (!strcmp(cmd, "CAL") && (nargs == 0 || nargs == 2)) ||
                 (strcmp(cmd, "MOVE") && strcmp(cmd, "CAL") && nargs == 0);
  if (!countOk) { replyError(ERR_BAD_ARGUMENT); return; }
  for (uint8_t i = 0; i < nargs; i++) {
    if (!parseInt(words[i + 1], &a[i])) { replyError(ERR_BAD_ARGUMENT); return; }
  }

  if (!strcmp(cmd, "STATUS")) { replyStatus(); return; }  // STATUS does not clear lastError
  if (!strcmp(cmd, "PING")) {
    reply("OK PONG");
  } else if (!strcmp(cmd, "MOVE")) {
    if (a[0] > 255) { replyError(ERR_OUT_OF_RANGE); return; }
    int32_t s = nargs == 2 ? a[1] : SPEED_DEFAULT;  // speeds are clamped, not rejected
    if (s < SPEED_MIN) s = SPEED_MIN;
    if (s > SPEED_MAX) s = SPEED_MAX;
    speed = (uint16_t)s;
    targetM = a[0] * 1000L;
    moving = targetM != posM;
    attachServo();
    Serial.print(F("OK MOVE target="));
    Serial.print(a[0]);
    Serial.print(F(" speed="));
    Serial.print(speed);
    Serial.print('\n');
  } else if (!strcmp(cmd, "STOP")) {
    targetM = posM;
    moving = false;
    Serial.print(F("OK STOP pos="));
    Serial.print(roundedPos());
    Serial.print('\n');
  } else if (!strcmp(cmd, "DETACH")) {
    targetM = posM;
    moving = false;
    detachServo();
    reply("OK DETACH");
  } else {  // CAL
    if (nargs == 2) {
      if (!validCalibration((uint16_t)a[0], (uint16_t)a[1]) || a[0] > 65535 || a[1] > 65535) {
        replyError(ERR_OUT_OF_RANGE);
        return;
      }
      if (!writeCalibration((uint16_t)a[0], (uint16_t)a[1])) { replyError(ERR_EEPROM_WRITE); return; }
      openUs = (uint16_t)a[0];
      closedUs = (uint16_t)a[1];
      calFromEeprom = true;
      if (attached) writePulse();
    }
    replyCalibration();
  }
  lastError = ERR_NONE;
}

void readSerial() {
  while (Serial.available() > 0) {
    int c = Serial.read();
    if (c == '\n') {
      line[lineLen] = 0;
      handleLine();
      lineLen = 0;
      lineTooLong = false;
      lineBadChar = false;
    } else if (lineLen > MAX_LINE) {
      lineTooLong = true;  // keep discarding until the line ends, then reply once
    } else {
      if (c == 0) lineBadChar = true;  // a NUL would end the C string early
      line[lineLen++] = (char)c;
    }
  }
}

void setup() {
  setupTimer1();
  detachServo();  // no pulses until the first MOVE: the servo does not jump at power-up
  calFromEeprom = readCalibration(&openUs, &closedUs);
  if (!calFromEeprom) {
    openUs = DEFAULT_OPEN_US;
    closedUs = DEFAULT_CLOSED_US;
  }
  Serial.begin(115200);
  Serial.print(F("READY gripcad_servo " FIRMWARE_VERSION " proto="));
  Serial.print(PROTOCOL_VERSION);
  Serial.print(calFromEeprom ? F(" cal=eeprom\n") : F(" cal=default\n"));
  lastMs = millis();
}

void loop() {
  readSerial();
  ramp();
}
