#include "serial_log.h"

#include <Arduino.h>
#include <stdlib.h>
#include <util/crc16.h>

#include "robot.h"

static char line[64];
static uint8_t length;

static void put(char c) { line[length++] = c; }

static void put_text(const char *text) {
  while (*text) put(*text++);
}

static void put_field(uint32_t value) {
  char digits[11];
  put(',');
  put_text(ultoa(value, digits, 10));
}

static void send() {
  static const char hex[] = "0123456789ABCDEF";
  uint8_t crc = 0;
  for (uint8_t i = 0; i < length; ++i) crc = _crc8_ccitt_update(crc, line[i]);
  put('*');
  put(hex[crc >> 4]);
  put(hex[crc & 0x0F]);
  put('\n');
  Serial.write(line, length);
  length = 0;
}

void log_begin() {
  Serial.begin(SCPG_SERIAL_BAUD);
  put('H');
  put_field(SCPG_LOG_PROTOCOL);
  put(',');
  put_text(SCPG_FIRMWARE_VERSION);
  put(',');
  put_text(SCPG_ROBOT_HASH);
  send();
}

void log_step(uint32_t step, const Gait &g, uint16_t fsr, uint8_t terrain, uint32_t t_us) {
  put('S');
  put_field(step);
  put_field(g.gait);
  put_field(g.phase);
  put(',');
  for (uint8_t i = 0; i < SCPG_NEURONS; ++i) put((g.net.spikes >> i) & 1 ? '1' : '0');
  put_field(fsr);
  put_field(terrain);
  put_field(g.transition);
  put_field(t_us);
  send();
}

void log_error(uint32_t step, const char *what, uint8_t detail) {
  put('E');
  put_field(step);
  put(',');
  put_text(what);
  put_field(detail);
  send();
}
