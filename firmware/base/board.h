// The sketch's plain outputs and inputs: the motor shield, the hatch servo, the button, the battery.
#pragma once
#include <stdint.h>

#include "core/base.h"

namespace board {
void begin();
void drive(const WheelOut& left, const WheelOut& right);  // Timer2 PWM, direction and brake lines
void servo(uint8_t deg);                                   // Timer1 OC1B: 500..2500 us for 0..180 deg
bool tray_present();                                       // the payload button, LOW = pressed
uint16_t battery_adc();                                    // the divider on A1, 10 bits
}  // namespace board
