// MPU6050 registers: PWR_MGMT_1 0x6B, WHO_AM_I 0x75, GYRO_CONFIG 0x1B, GYRO_ZOUT_H/L 0x47/0x48.
#include "imu.h"

#include <Arduino.h>
#include <Wire.h>

#include "pins.h"

namespace imu {

static bool write_register(uint8_t reg, uint8_t value) {
  Wire.beginTransmission(IMU_I2C_ADDRESS);
  Wire.write(reg);
  Wire.write(value);
  return Wire.endTransmission() == 0;
}

// Point at `reg`, then read `count` bytes into `out`; false if the IMU does not answer.
static bool read_registers(uint8_t reg, uint8_t* out, uint8_t count) {
  Wire.beginTransmission(IMU_I2C_ADDRESS);
  Wire.write(reg);
  if (Wire.endTransmission() != 0) return false;
  if (Wire.requestFrom(IMU_I2C_ADDRESS, count) != count) return false;
  for (uint8_t i = 0; i < count; ++i) out[i] = uint8_t(Wire.read());
  return true;
}

bool begin() {
  uint8_t who = 0;
  return write_register(0x6B, 0) && read_registers(0x75, &who, 1) && who == 0x68 && write_register(0x1B, 0);
}

int16_t gyro_z() {
  uint8_t raw[2];
  if (!read_registers(0x47, raw, 2)) return 0;
  return int16_t(uint16_t(raw[0]) << 8 | raw[1]);
}

}  // namespace imu
