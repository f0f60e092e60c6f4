// PCF8574 mapping: P0 RS, P1 RW, P2 EN, P3 backlight, P4-P7 D4-D7; data latched on EN's falling edge.
#include "lcd.h"

#include <Arduino.h>
#include <Wire.h>

#include "pins.h"

namespace lcd {

constexpr uint8_t RS = 0x01, EN = 0x04, BACKLIGHT = 0x08;
static char shown[2][LCD_WIDTH];
static uint8_t cursor_row = 0xFF, cursor_col = 0xFF;  // where the next character lands, unknown at first

static void nibble(uint8_t bits) {  // bits: D7-D4 in the high half, RS in bit 0
  Wire.beginTransmission(LCD_I2C_ADDRESS);
  Wire.write(uint8_t(bits | BACKLIGHT | EN));
  Wire.write(uint8_t(bits | BACKLIGHT));
  Wire.endTransmission();
}

static void send(uint8_t value, uint8_t mode) {
  nibble(uint8_t((value & 0xF0) | mode));
  nibble(uint8_t((value << 4) | mode));
}

void begin() {
  delay(50);
  static const uint8_t init[] = {0x33, 0x32, 0x28, 0x0C, 0x06, 0x01};
  for (uint8_t command : init) {
    send(command, 0);
    delay(5);
  }
  for (auto& row : shown)
    for (char& c : row) c = ' ';
  cursor_row = cursor_col = 0;
}

void update(const char lines[2][LCD_WIDTH + 1]) {
  for (uint8_t row = 0; row < 2; ++row) {
    for (uint8_t col = 0; col < LCD_WIDTH; ++col) {
      if (shown[row][col] == lines[row][col]) continue;
      if (row != cursor_row || col != cursor_col) send(uint8_t(0x80 | (row ? 0x40 : 0x00) | col), 0);
      send(uint8_t(lines[row][col]), RS);
      shown[row][col] = lines[row][col];
      cursor_row = row;
      cursor_col = uint8_t(col + 1);
      return;
    }
  }
}

}  // namespace lcd
