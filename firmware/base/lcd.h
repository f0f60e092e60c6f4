// The 16x2 HD44780 LCD behind its PCF8574 I2C backpack.
#pragma once
#include <stdint.h>

#include "core/lcd_messages.h"

namespace lcd {
void begin();  // 4-bit init: 0x33, 0x32, 0x28, 0x0C, 0x06, 0x01
// Bring the display toward `lines`, one changed character a call, so the loop never waits long.
void update(const char lines[2][LCD_WIDTH + 1]);
}  // namespace lcd
