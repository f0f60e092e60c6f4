// The battery's charge from its voltage through the divider on A1 (battery_sense).
#pragma once
#include <stdint.h>

// Percent 0..100 from a 10-bit ADC reading (0..1023, AVcc reference); 255 (unknown) when the pin
// reads below cfg::BATTERY_FLOOR_MV: no divider fitted, a floating or grounded pin.
uint8_t battery_percent(uint16_t adc);
