// The centering law: every division rounds down (Python's //), so the Python base computes the same.
#include "centering.h"

#include "config.h"
#include "fixed.h"

CenteringRule centering_rule(uint8_t left_cm, uint8_t right_cm) {
  const uint8_t nearest = left_cm < right_cm ? left_cm : right_cm;
  if (nearest < cfg::WALL_CLOSE_CM && left_cm != right_cm)
    return left_cm < right_cm ? CenteringRule::WALL_LEFT : CenteringRule::WALL_RIGHT;
  const int16_t gap = left_cm > right_cm ? left_cm - right_cm : right_cm - left_cm;
  if (gap > cfg::INTERSECTION_CM) return CenteringRule::INTERSECTION;
  if (gap <= cfg::CENTERED_CM) return CenteringRule::CENTRED;
  return CenteringRule::TRACKING;
}

void WallCentering::reset() {
  fresh_ = true;
  next_us_ = last_us_ = 0;
  signal_ = Signal::NONE;
  error_ = 0;
  rate_m_ = 0;
  left0_ = right0_ = 0;
  steer_ = 0;
  integral_m_ = 0;
  rule_ = CenteringRule::CENTRED;
}

// round(speed x inner / cruise), halves up
static int16_t inner_pwm(uint8_t speed) {
  return int16_t((2 * int32_t(speed) * cfg::INNER_PWM + cfg::CRUISE_PWM) / (2 * cfg::CRUISE_PWM));
}

int16_t WallCentering::update(uint32_t now_us, uint8_t left_cm, uint8_t right_cm, int32_t turn,
                              uint8_t speed_pwm) {
  if (!fresh_ && int32_t(now_us - next_us_) < 0) return steer_;
  fresh_ = false;
  next_us_ = now_us + cfg::CENTERING_PERIOD_US;
  const int16_t inner = inner_pwm(speed_pwm);
  const int16_t authority = int16_t(speed_pwm) - inner;
  const CenteringRule rule = rule_ = centering_rule(left_cm, right_cm);
  if (rule == CenteringRule::WALL_LEFT || rule == CenteringRule::WALL_RIGHT) {
    // the inner wheel slows from `inner` at WALL_CLOSE_CM to 0 at contact
    const uint8_t nearest = left_cm < right_cm ? left_cm : right_cm;
    const int16_t away = int16_t(speed_pwm) -
        int16_t((2 * int32_t(inner) * nearest + cfg::WALL_CLOSE_CM) / (2 * cfg::WALL_CLOSE_CM));
    steer_ = rule == CenteringRule::WALL_LEFT ? int16_t(-away) : away;
    return steer_;
  }
  int32_t proportional, damping;
  pd(now_us, rule, left_cm, right_cm, turn, proportional, damping);
  const int32_t steer_m = proportional + integral_m_ + damping;
  const int32_t authority_m = int32_t(authority) * 1000;
  if ((steer_m < 0 ? -steer_m : steer_m) < authority_m) {  // no wind-up while saturated
    const int32_t limit = cfg::INTEGRAL_SHARE_M * authority;
    integral_m_ += int32_t(floor_div(int64_t(proportional) * cfg::CENTERING_PERIOD_US, cfg::INTEGRAL_TIME_US));
    integral_m_ = clamp32(integral_m_, -limit, limit);
  }
  steer_ = int16_t(clamp32(int32_t(floor_div(int64_t(steer_m) + 500, 1000)), -authority, authority));
  return steer_;
}

void WallCentering::pd(uint32_t now_us, CenteringRule rule, uint8_t left_cm, uint8_t right_cm, int32_t turn,
                       int32_t& proportional, int32_t& damping) {
  const uint8_t blind = cfg::SENSOR_MAX_CM;
  if (rule == CenteringRule::INTERSECTION || (left_cm >= blind && right_cm >= blind)) {
    if (signal_ != Signal::HOLD) {
      signal_ = Signal::HOLD;
      left0_ = left_cm;
      right0_ = right_cm;
    }
    const int16_t dl = int16_t(left_cm) - left0_, dr = int16_t(right_cm) - right0_;
    const int32_t closer = 2 * ((dl < 0 ? dl : 0) - (dr < 0 ? dr : 0));  // < 0: push right
    proportional = int32_t(floor_div(int64_t(cfg::TURN_DAMPING_M) * turn, cfg::GYRO_DPS)) +
                   cfg::CENTERING_KP_M * closer;
    damping = 0;
    return;
  }
  const int16_t error = int16_t(left_cm) - right_cm;
  if (signal_ == Signal::GAP) {
    const int64_t raw_m = floor_div(int64_t(error - error_) * 1000000000LL, int64_t(now_us - last_us_));
    rate_m_ += int32_t(floor_div(cfg::RATE_SMOOTHING_M * (raw_m - rate_m_), 1000));
  }
  signal_ = Signal::GAP;
  error_ = error;
  last_us_ = now_us;
  proportional = rule == CenteringRule::CENTRED ? 0 : cfg::CENTERING_KP_M * error;
  damping = int32_t(floor_div(int64_t(cfg::CENTERING_KD_M) * rate_m_, 1000));
}
