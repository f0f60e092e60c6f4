// Wall centering while going forward (SPEC §2), in integers; rdbot.base.centering is its Python twin.
//
// The rules pick the law from the two side distances: a wall closer than WALL_CLOSE_CM: steer away,
// the inner wheel slowing toward 0 as the wall comes closer; |L-R| > INTERSECTION_CM: go straight
// (the gyro's turn damped out, away from a side coming closer); |L-R| <= CENTERED_CM: straight;
// else a PID on L-R toward the larger side. Terms are in thousandths of a PWM step ("milli-PWM").
#pragma once
#include <stdint.h>

enum class CenteringRule : uint8_t { WALL_LEFT, WALL_RIGHT, INTERSECTION, CENTRED, TRACKING };

CenteringRule centering_rule(uint8_t left_cm, uint8_t right_cm);

class WallCentering {
 public:
  WallCentering() { reset(); }
  void reset();
  // The steering differential in PWM (positive: slow the left wheel, turn left), held between the
  // 20 Hz updates. `turn` is the gyro's dead-banded rate in cfg::GYRO_DPS units, clockwise > 0.
  int16_t update(uint32_t now_us, uint8_t left_cm, uint8_t right_cm, int32_t turn, uint8_t speed_pwm);
  CenteringRule rule() const { return rule_; }

 private:
  enum class Signal : uint8_t { NONE, GAP, HOLD };
  void pd(uint32_t now_us, CenteringRule rule, uint8_t left_cm, uint8_t right_cm, int32_t turn,
          int32_t& proportional, int32_t& damping);
  bool fresh_;  // no update since the last reset: the next one computes at once
  uint32_t next_us_, last_us_;
  Signal signal_;
  int16_t error_;   // L-R at the previous update
  int32_t rate_m_;  // smoothed d(L-R)/dt, thousandths of cm/s
  uint8_t left0_, right0_;  // the sides when the intersection began
  int16_t steer_;
  int32_t integral_m_;
  CenteringRule rule_;
};
