// The base controller (SPEC §2), sans-I/O: time, received bytes and a sensor sample in; actuators out.
//
// The same shape and the same decisions as the Python rdbot.base.BaseController.tick (its module
// docstring lists them), in integer arithmetic. One `tick`: integrate the gyro (or calibrate it)
// and the odometry over the interval just elapsed, clear obstacle holds whose sensor reads clear,
// act on the commands received, run the safety checks (front, back and side obstacle, watchdog, pivot
// reached, tray taken), steer and ramp the wheels, and encode telemetry when its 50 ms are due.
// Time is micros() (uint32, wrapping every 71 minutes: only differences are used).
#pragma once
#include <stdint.h>

#include "centering.h"
#include "lcd_messages.h"
#include "wire.h"

struct Sensors {
  uint8_t left_cm, right_cm, front_cm, back_cm;  // 200 = no echo
  int16_t gyro_z_raw;                            // 131 LSB per deg/s, clockwise > 0
  uint8_t button;                                // 1 = tray present
  uint8_t battery_pct;                           // 0..100, 255 unknown
};

struct WheelOut {
  uint8_t pwm;
  uint8_t forward;  // direction line: 1 forward
  uint8_t brake;    // brake line: 1 braked (stopped and meant to stay stopped)
};

struct Actuators {
  WheelOut left, right;
  uint8_t servo_deg;
  char lcd[2][LCD_WIDTH + 1];
  uint8_t tx[wire::TELEMETRY_SIZE];
  uint8_t tx_length;  // 0 or 12: bytes to send now
};

enum class Mode : uint8_t {
  CALIBRATING, STOPPED, FORWARD, BACKWARD, PIVOT_LEFT, PIVOT_RIGHT, OBSTACLE_STOP, WATCHDOG_STOP, DELIVERY,
};

struct BaseStats {
  uint32_t commands, refused, bad_arguments, obstacle_stops, watchdog_trips;
};

class BaseCore {
 public:
  BaseCore();
  void tick(uint32_t now_us, const uint8_t* received, uint16_t count, const Sensors& sensors, Actuators& out);
  // The IMU did not answer at start: show the error, never calibrate, so never move.
  void imu_missing();

  Mode mode() const;
  bool calibrated() const { return samples_ >= cfg_calibration_samples(); }
  int64_t yaw() const { return yaw_; }  // cfg::YAW_DEGREE units, clockwise > 0, not wrapped
  int32_t gyro_sum() const { return sample_sum_; }
  int16_t left_pwm() const { return left_; }
  int16_t right_pwm() const { return right_; }
  CenteringRule centering_rule() const { return centering_.rule(); }
  const BaseStats& stats() const { return stats_; }
  const wire::DecoderStats& protocol_stats() const { return decoder_.stats(); }

 private:
  static uint16_t cfg_calibration_samples();
  void on_command(const wire::Command& c);
  void on_drive(const wire::Command& c);
  void on_pivot(const wire::Command& c);
  void on_unlock(const wire::Command& c);
  void on_servo(const wire::Command& c);
  void on_lcd(const wire::Command& c);
  bool motion_allowed() const { return calibrated() && !delivery_; }
  void halt();
  void event(wire::Event e);
  void integrate(uint32_t dt_us, int16_t gyro_raw);
  void safety(uint32_t now_us, uint8_t front, uint8_t back, uint8_t side, bool button);
  void obstacle_stop();
  void targets(uint32_t now_us, const Sensors& s, int16_t& left, int16_t& right);
  void drive_wheels(uint32_t now_us, const Sensors& s);
  void telemetry(const Sensors& s, uint8_t front, uint8_t back, Actuators& out);

  wire::CommandDecoder decoder_;
  WallCentering centering_;
  bool started_, checked_form_, imu_missing_;
  uint32_t t_last_, last_packet_, next_telemetry_, next_step_;
  bool watchdog_tripped_, ramping_;
  Mode motion_;  // STOPPED or one of the four motions
  uint8_t speed_;
  bool pivot_goal_set_;
  int64_t pivot_goal_;
  int16_t left_, right_, left_target_, right_target_;
  bool front_hold_, back_hold_, side_hold_, delivery_, hatch_open_;
  uint8_t servo_deg_;
  char lcd_[2][LCD_WIDTH + 1];
  uint16_t samples_;
  int32_t sample_sum_;
  int32_t turn_;  // the gyro's rate past its dead band, cfg::GYRO_DPS units
  int64_t yaw_;
  int64_t odometry_;  // distance not yet reported, cfg::ODOMETRY_CM units
  uint8_t odometer_;  // the running sum of reported cm, mod 256 (the 0xBC form's byte 9)
  struct Pending { uint8_t event, left; };
  Pending events_[8];
  uint8_t event_head_, event_count_;
  BaseStats stats_;
};
