// The core's C interface for the host build (a shared library loaded by rdbot.base.firmware with ctypes).
//
// Python owns the memory: it asks `rd_size`, allocates that many bytes and constructs the core in
// place with `rd_init`, so the host build uses no heap either.
#include <new>
#include <stdint.h>
#include <string.h>

#include "../core/base.h"
#include "../core/battery.h"
#include "../core/config.h"
#include "../core/crc8.h"
#include "../core/lcd_messages.h"

extern "C" {

uint32_t rd_size() { return sizeof(BaseCore); }
void rd_init(void* memory) { new (memory) BaseCore(); }
void rd_imu_missing(void* core) { static_cast<BaseCore*>(core)->imu_missing(); }

void rd_tick(void* core, uint32_t now_us, const uint8_t* received, uint16_t count, const Sensors* sensors,
             Actuators* out) {
  static_cast<BaseCore*>(core)->tick(now_us, received, count, *sensors, *out);
}

// mode, calibrated, left_pwm, right_pwm, centering rule, then the counters:
// commands, refused, bad_arguments, obstacle_stops, watchdog_trips,
// bytes_in, packets, dropped_bytes, crc_failures, unknown_actions, seed_refused
void rd_state(const void* core, int32_t out[16]) {
  const BaseCore& c = *static_cast<const BaseCore*>(core);
  const BaseStats& s = c.stats();
  const wire::DecoderStats& d = c.protocol_stats();
  const int32_t values[16] = {int32_t(c.mode()), c.calibrated(), c.left_pwm(), c.right_pwm(),
                              int32_t(c.centering_rule()), int32_t(s.commands), int32_t(s.refused),
                              int32_t(s.bad_arguments), int32_t(s.obstacle_stops), int32_t(s.watchdog_trips),
                              int32_t(d.bytes_in), int32_t(d.packets), int32_t(d.dropped_bytes),
                              int32_t(d.crc_failures), int32_t(d.unknown_actions), int32_t(d.seed_refused)};
  memcpy(out, values, sizeof values);
}

int64_t rd_yaw(const void* core) { return static_cast<const BaseCore*>(core)->yaw(); }
int32_t rd_gyro_sum(const void* core) { return static_cast<const BaseCore*>(core)->gyro_sum(); }

// The codec on its own, for the golden vectors.
uint8_t rd_crc8(const uint8_t* data, uint8_t length) { return crc8(data, length); }
void rd_encode_telemetry(const wire::TelemetryFields* fields, uint8_t checked, uint8_t out[12]) {
  wire::encode_telemetry(*fields, checked != 0, out);
}
uint32_t rd_decoder_size() { return sizeof(wire::CommandDecoder); }
void rd_decoder_init(void* memory) { new (memory) wire::CommandDecoder(); }
// Feed `count` bytes; writes up to `room` commands (action, arg, checked as three int32 each) and
// returns how many the bytes completed.
uint32_t rd_decode(void* decoder, const uint8_t* data, uint32_t count, int32_t* out, uint32_t room) {
  wire::CommandDecoder& d = *static_cast<wire::CommandDecoder*>(decoder);
  uint32_t found = 0;
  for (uint32_t i = 0; i < count; ++i) {
    d.push(data[i]);
    wire::Command c;
    while (d.next(c)) {
      if (found < room) {
        out[3 * found] = c.action;
        out[3 * found + 1] = c.arg;
        out[3 * found + 2] = c.checked;
      }
      ++found;
    }
  }
  return found;
}
void rd_decoder_stats(const void* decoder, uint32_t out[6]) {
  const wire::DecoderStats& s = static_cast<const wire::CommandDecoder*>(decoder)->stats();
  const uint32_t values[6] = {s.bytes_in, s.packets, s.dropped_bytes, s.crc_failures, s.unknown_actions,
                              s.seed_refused};
  memcpy(out, values, sizeof values);
}

uint8_t rd_battery_percent(uint16_t adc) { return battery_percent(adc); }
uint8_t rd_lcd_message(int32_t id, char lines[2][LCD_WIDTH + 1]) { return lcd_message(id, lines); }

// The compiled figures by name (the Python base's rdbot.base.fixed names), INT64_MIN if unknown.
int64_t rd_config(const char* name) {
  struct Entry { const char* name; int64_t value; };
  static const Entry table[] = {
      {"cruise_pwm", cfg::CRUISE_PWM}, {"inner_pwm", cfg::INNER_PWM}, {"pivot_pwm", cfg::PIVOT_PWM},
      {"ramp_step_pwm", cfg::RAMP_STEP_PWM}, {"ramp_period_us", cfg::RAMP_PERIOD_US},
      {"telemetry_period_us", cfg::TELEMETRY_PERIOD_US}, {"sensor_max_cm", cfg::SENSOR_MAX_CM},
      {"front_stop_cm", cfg::FRONT_STOP_CM}, {"back_stop_cm", cfg::BACK_STOP_CM},
      {"side_stop_cm", cfg::SIDE_STOP_CM},
      {"intersection_cm", cfg::INTERSECTION_CM}, {"wall_close_cm", cfg::WALL_CLOSE_CM},
      {"centered_cm", cfg::CENTERED_CM}, {"centering_period_us", cfg::CENTERING_PERIOD_US},
      {"centering_kp_m", cfg::CENTERING_KP_M}, {"centering_kd_m", cfg::CENTERING_KD_M},
      {"rate_smoothing_m", cfg::RATE_SMOOTHING_M}, {"turn_damping_m", cfg::TURN_DAMPING_M},
      {"integral_time_us", cfg::INTEGRAL_TIME_US}, {"integral_share_m", cfg::INTEGRAL_SHARE_M},
      {"calibration_samples", cfg::CALIBRATION_SAMPLES}, {"gyro_dps", cfg::GYRO_DPS},
      {"gyro_dead_band", cfg::GYRO_DEAD_BAND}, {"yaw_degree", cfg::YAW_DEGREE},
      {"servo_locked_deg", cfg::SERVO_LOCKED_DEG}, {"servo_unlocked_deg", cfg::SERVO_UNLOCKED_DEG},
      {"watchdog_us", cfg::WATCHDOG_US}, {"event_repeats", cfg::EVENT_REPEATS},
      {"event_queue", cfg::EVENT_QUEUE}, {"full_speed_um_s", cfg::FULL_SPEED_UM_S},
      {"dead_pwm", cfg::DEAD_PWM}, {"odometry_cm", cfg::ODOMETRY_CM}, {"max_pivot_deg", cfg::MAX_PIVOT_DEG},
      {"battery_divider_m", cfg::BATTERY_DIVIDER_M}, {"battery_empty_mv", cfg::BATTERY_EMPTY_MV},
      {"battery_full_mv", cfg::BATTERY_FULL_MV}, {"battery_floor_mv", cfg::BATTERY_FLOOR_MV},
      {"adc_reference_mv", cfg::ADC_REFERENCE_MV},
  };
  for (const Entry& e : table)
    if (strcmp(e.name, name) == 0) return e.value;
  return INT64_MIN;
}

}  // extern "C"
