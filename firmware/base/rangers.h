// The four one-pin ultrasonic rangers (PING)))-style), read in turn without blocking the loop.
#pragma once
#include <stdint.h>

namespace rangers {
void begin();
// Advance the cycle: every 12.5 ms the current ranger's echo is taken and the next one triggered,
// so each of the four is read at 20 Hz.
void poll(uint32_t now_us);
// The latest distances in cm, left, right, front, back; 200 (no echo) until measured or when silent.
void read(uint8_t cm[4]);
}  // namespace rangers
