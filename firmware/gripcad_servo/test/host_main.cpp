// Runs gripcad_servo.ino on the host. stdin: one item per line. "@<ms>" sets millis() and runs loop();
// "@P" prints "PULSE <OCR1A/2> <OC1A connected 0/1>"; any other line (raw bytes, "\n" included) goes to the
// sketch's serial input and loop() runs once. argv[1] (optional): the EEPROM's first bytes as hex.
#include "Arduino.h"
#include "EEPROM.h"
#include <stdlib.h>

uint8_t TCCR1A, TCCR1B;
uint16_t ICR1, OCR1A;
unsigned long host_millis = 0;
HostSerial Serial;
HostEEPROM EEPROM;

void setup();
void loop();

int main(int argc, char **argv) {
  memset(EEPROM.mem, 0xFF, sizeof EEPROM.mem);
  if (argc > 1) {
    for (int i = 0; argv[1][2 * i] && argv[1][2 * i + 1]; i++) {
      char byte[3] = {argv[1][2 * i], argv[1][2 * i + 1], 0};
      EEPROM.mem[i] = (uint8_t)strtoul(byte, NULL, 16);
    }
  }
  setup();
  static unsigned char buf[512];
  int n = 0, c;
  while ((c = getchar()) != EOF) {
    buf[n++] = (unsigned char)c;
    if (c != '\n' && n < (int)sizeof buf) continue;
    if (buf[0] == '@' && n >= 2 && buf[1] == 'P') {
      printf("PULSE %u %d\n", OCR1A / 2, (TCCR1A & _BV(COM1A1)) ? 1 : 0);
    } else if (buf[0] == '@') {
      buf[n - 1] = 0;
      host_millis = strtoul((char *)buf + 1, NULL, 10);
      loop();
    } else {
      memcpy(Serial.rx, buf, n);
      Serial.head = 0;
      Serial.tail = n;
      loop();
    }
    fflush(stdout);
    n = 0;
  }
  return 0;
}
