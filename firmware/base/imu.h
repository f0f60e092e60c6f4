// The MPU6050 gyro's Z axis over I2C (Wire).
#pragma once
#include <stdint.h>

namespace imu {
// Wake it, check WHO_AM_I (0x68) and set +-250 deg/s; false when it does not answer.
bool begin();
// The raw int16 gyro Z (131 LSB per deg/s); 0 if the read fails.
int16_t gyro_z();
}  // namespace imu
