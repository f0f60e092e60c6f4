// Battery percent: linear between the empty and full voltages, in whole millivolts, rounded down.
#include "battery.h"

#include "config.h"

uint8_t battery_percent(uint16_t adc) {
  const uint32_t pin_mv = uint32_t(adc) * cfg::ADC_REFERENCE_MV / 1023;
  if (pin_mv < cfg::BATTERY_FLOOR_MV) return 255;
  const uint32_t battery_mv = pin_mv * cfg::BATTERY_DIVIDER_M / 1000;
  if (battery_mv <= cfg::BATTERY_EMPTY_MV) return 0;
  const uint32_t percent = (battery_mv - cfg::BATTERY_EMPTY_MV) * 100 / (cfg::BATTERY_FULL_MV - cfg::BATTERY_EMPTY_MV);
  return percent > 100 ? 100 : uint8_t(percent);
}
