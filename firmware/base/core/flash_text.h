// Constant text kept in flash on the AVR (its string literals would otherwise be copied to RAM).
#pragma once
#include <stdint.h>
#ifdef __AVR__
#include <avr/pgmspace.h>
#define FLASH_TEXT(s) (__extension__({ static const char text_[] PROGMEM = (s); &text_[0]; }))
inline char flash_char(const char* p) { return char(pgm_read_byte(p)); }
#else
#define FLASH_TEXT(s) (s)
inline char flash_char(const char* p) { return *p; }
#endif
