// The base's figures (SPEC §2), in the integer units the firmware computes in.
//
// These are rdbot.base.BaseConfig's defaults turned into whole numbers: times in microseconds,
// coefficients in thousandths ("_M" = milli), the gyro in raw LSB. The Python base derives the same
// integers from its configuration (rdbot.base.fixed), and a test checks the two agree.
#pragma once
#include <stdint.h>

namespace cfg {

constexpr uint8_t CRUISE_PWM = 180;
constexpr uint8_t INNER_PWM = 130;  // the inner wheel when steering, at cruise; scaled for other speeds
constexpr uint8_t PIVOT_PWM = 180;
constexpr uint8_t RAMP_STEP_PWM = 6;
constexpr uint32_t RAMP_PERIOD_US = 12000;
constexpr uint32_t TELEMETRY_PERIOD_US = 50000;
constexpr uint8_t SENSOR_MAX_CM = 200;  // what a ranger reports when nothing answers
constexpr uint8_t FRONT_STOP_CM = 20;
constexpr uint8_t BACK_STOP_CM = 15;
constexpr uint8_t SIDE_STOP_CM = 6;  // a side ranger this close while driving either way: stop
constexpr uint8_t INTERSECTION_CM = 50;
constexpr uint8_t WALL_CLOSE_CM = 15;
constexpr uint8_t CENTERED_CM = 4;
constexpr uint32_t CENTERING_PERIOD_US = 50000;
constexpr int32_t CENTERING_KP_M = 600;    // PWM of steering per cm of L-R, thousandths
constexpr int32_t CENTERING_KD_M = 1500;   // PWM per cm/s of change of L-R, thousandths
constexpr int32_t RATE_SMOOTHING_M = 300;  // weight of each new d(L-R)/dt sample, thousandths
constexpr int32_t TURN_DAMPING_M = 6000;   // PWM per deg/s of turn at intersections, thousandths
constexpr uint32_t INTEGRAL_TIME_US = 4000000;
constexpr int32_t INTEGRAL_SHARE_M = 600;  // the integral's bound, thousandths of the authority
constexpr uint16_t CALIBRATION_SAMPLES = 500;
constexpr int32_t GYRO_LSB_PER_DPS = 131;
// One deg/s in the unit the yaw is integrated in: raw LSB x calibration samples.
constexpr int32_t GYRO_DPS = GYRO_LSB_PER_DPS * CALIBRATION_SAMPLES;
constexpr int32_t GYRO_DEAD_BAND = GYRO_DPS;  // 1 deg/s
constexpr int64_t YAW_DEGREE = int64_t(GYRO_DPS) * 1000000;  // 1 degree of yaw: GYRO_DPS x 1 s in us
constexpr uint8_t SERVO_LOCKED_DEG = 0;
constexpr uint8_t SERVO_UNLOCKED_DEG = 90;
constexpr uint32_t WATCHDOG_US = 3000000;
constexpr uint8_t EVENT_REPEATS = 3;
constexpr uint8_t EVENT_QUEUE = 8;  // events waiting to be sent; the oldest goes when a ninth comes
constexpr int32_t FULL_SPEED_UM_S = 450000;  // a wheel's ground speed at PWM 255, micrometres/s
constexpr uint8_t DEAD_PWM = 30;             // no motion up to this PWM
// 1 cm of travel in the odometry's unit: (left + right speed, um/s) x us.
constexpr int64_t ODOMETRY_CM = 2LL * 10000 * 1000000;
constexpr int32_t MAX_PIVOT_DEG = 360;
constexpr int32_t UNLOCK_CODE_MAX = 999999;

// The battery: its voltage through a divider on A1 (battery_sense), a 10-bit ADC on AVcc.
constexpr uint32_t ADC_REFERENCE_MV = 5000;
constexpr uint32_t BATTERY_DIVIDER_M = 3000;  // battery volts per volt at the pin, thousandths
constexpr uint32_t BATTERY_EMPTY_MV = 6600;   // a 2S pack: 3.3 V a cell
constexpr uint32_t BATTERY_FULL_MV = 8400;    // 4.2 V a cell
constexpr uint32_t BATTERY_FLOOR_MV = 100;    // below this at the pin: no divider fitted

}  // namespace cfg
