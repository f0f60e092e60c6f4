// CRC-8 of the wire (SPEC §1): polynomial 0x07, initial value 0, no reflection, no final xor.
#pragma once
#include <stdint.h>

uint8_t crc8(const uint8_t* data, uint8_t length);
