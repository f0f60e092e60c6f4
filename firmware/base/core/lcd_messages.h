// SPEC §1's LCD message table: the two 16-character lines of each message id.
#pragma once
#include <stdint.h>

constexpr uint8_t LCD_WIDTH = 16;
constexpr int32_t LCD_STARS_BASE = 100;  // LCD_MSG 100+n: "Code: " and n stars
constexpr int32_t LCD_MAX_STARS = 6;

enum LcdMessage : uint8_t {
  LCD_CODE_OK = 1, LCD_CODE_WRONG = 2, LCD_ENTER_CODE = 3, LCD_READY = 4, LCD_ENJOY = 5,
  LCD_OBSTACLE = 6, LCD_BATTERY_LOW = 7,
};

// Fill `lines` (2 x 17 chars, NUL-terminated, space-padded) with message `id`; false for an unknown id.
bool lcd_message(int32_t id, char lines[2][LCD_WIDTH + 1]);
// The firmware's own message when the IMU does not answer at start.
void lcd_imu_error(char lines[2][LCD_WIDTH + 1]);
