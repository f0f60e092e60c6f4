// Integer helpers the core and the Python base share the meaning of (Python's // is floor division).
#pragma once
#include <stdint.h>

// floor(a / b) for b > 0, as Python's a // b.
inline int64_t floor_div(int64_t a, int64_t b) {
  int64_t q = a / b;
  return (a % b != 0 && a < 0) ? q - 1 : q;
}

inline int32_t clamp32(int32_t v, int32_t low, int32_t high) { return v < low ? low : (v > high ? high : v); }
