// The base controller's tick and its command handlers.
#include "base.h"

#include "config.h"
#include "fixed.h"

using wire::Command;

static_assert(cfg::EVENT_QUEUE == 8, "BaseCore::events_ holds cfg::EVENT_QUEUE events");

uint16_t BaseCore::cfg_calibration_samples() { return cfg::CALIBRATION_SAMPLES; }

BaseCore::BaseCore()
    : started_(false), checked_form_(false), imu_missing_(false), t_last_(0), last_packet_(0),
      next_telemetry_(0), next_step_(0), watchdog_tripped_(false), ramping_(false), motion_(Mode::STOPPED),
      speed_(0), pivot_goal_set_(false), pivot_goal_(0), left_(0), right_(0), left_target_(0),
      right_target_(0), front_hold_(false), back_hold_(false), side_hold_(false), delivery_(false), hatch_open_(false),
      servo_deg_(cfg::SERVO_LOCKED_DEG), lcd_{}, samples_(0), sample_sum_(0), turn_(0), yaw_(0),
      odometry_(0), odometer_(0), events_{}, event_head_(0), event_count_(0), stats_{} {
  lcd_message(LCD_READY, lcd_);
}

void BaseCore::imu_missing() {
  imu_missing_ = true;
  lcd_imu_error(lcd_);
}

Mode BaseCore::mode() const {
  if (!calibrated()) return Mode::CALIBRATING;
  if (delivery_) return Mode::DELIVERY;
  if (watchdog_tripped_) return Mode::WATCHDOG_STOP;
  if (motion_ == Mode::STOPPED && (front_hold_ || back_hold_ || side_hold_)) return Mode::OBSTACLE_STOP;
  return motion_;
}

void BaseCore::tick(uint32_t now_us, const uint8_t* received, uint16_t count, const Sensors& s, Actuators& out) {
  if (!started_) {
    started_ = true;
    t_last_ = last_packet_ = next_telemetry_ = next_step_ = now_us;
  }
  integrate(now_us - t_last_, s.gyro_z_raw);
  t_last_ = now_us;

  const uint8_t front = s.front_cm < cfg::SENSOR_MAX_CM ? s.front_cm : cfg::SENSOR_MAX_CM;
  const uint8_t back = s.back_cm < cfg::SENSOR_MAX_CM ? s.back_cm : cfg::SENSOR_MAX_CM;
  if (front_hold_ && front >= cfg::FRONT_STOP_CM) front_hold_ = false;
  if (back_hold_ && back >= cfg::BACK_STOP_CM) back_hold_ = false;
  const uint8_t side = s.left_cm < s.right_cm ? s.left_cm : s.right_cm;
  if (side_hold_ && side >= cfg::SIDE_STOP_CM) side_hold_ = false;

  for (uint16_t i = 0; i < count; ++i) {
    decoder_.push(received[i]);
    Command c;
    while (decoder_.next(c)) {
      last_packet_ = now_us;  // every valid packet feeds the watchdog
      watchdog_tripped_ = false;
      checked_form_ = c.checked;  // telemetry answers in the form of the latest valid command
      on_command(c);
    }
  }

  safety(now_us, front, back, side, s.button != 0);
  drive_wheels(now_us, s);
  out.tx_length = 0;
  if (int32_t(now_us - next_telemetry_) >= 0) {
    next_telemetry_ += ((now_us - next_telemetry_) / cfg::TELEMETRY_PERIOD_US + 1) * cfg::TELEMETRY_PERIOD_US;
    telemetry(s, front, back, out);
  }
  out.left = {uint8_t(left_ < 0 ? -left_ : left_), uint8_t(left_ > 0 || (left_ == 0 && left_target_ >= 0)),
              uint8_t(left_ == 0 && left_target_ == 0)};
  out.right = {uint8_t(right_ < 0 ? -right_ : right_),
               uint8_t(right_ > 0 || (right_ == 0 && right_target_ >= 0)),
               uint8_t(right_ == 0 && right_target_ == 0)};
  out.servo_deg = servo_deg_;
  for (uint8_t row = 0; row < 2; ++row)
    for (uint8_t col = 0; col <= LCD_WIDTH; ++col) out.lcd[row][col] = lcd_[row][col];
}

// -- commands ------------------------------------------------------------------------------------

void BaseCore::on_command(const Command& c) {
  switch (c.action) {
    case wire::FWD: case wire::BACK: on_drive(c); break;
    case wire::LEFT: case wire::RIGHT: on_pivot(c); break;
    case wire::STOP: ++stats_.commands; halt(); break;
    case wire::UNLOCK: on_unlock(c); break;
    case wire::OPEN_SERVO: case wire::CLOSE_SERVO: on_servo(c); break;
    case wire::LCD_MSG: on_lcd(c); break;
    default: ++stats_.commands; break;  // HEARTBEAT
  }
}

void BaseCore::on_drive(const Command& c) {
  const bool forward = c.action == wire::FWD;
  if (c.arg < 0 || c.arg > 255) {
    ++stats_.bad_arguments;
  } else if (!motion_allowed() || side_hold_ || (forward ? front_hold_ : back_hold_)) {
    ++stats_.refused;
  } else {
    ++stats_.commands;
    const Mode motion = forward ? Mode::FORWARD : Mode::BACKWARD;
    if (motion != motion_) centering_.reset();
    motion_ = motion;
    speed_ = c.arg ? uint8_t(c.arg) : cfg::CRUISE_PWM;
    pivot_goal_set_ = false;
  }
}

void BaseCore::on_pivot(const Command& c) {
  const bool clockwise = c.action == wire::RIGHT;
  if (c.arg < 0 || c.arg > cfg::MAX_PIVOT_DEG) {
    ++stats_.bad_arguments;
  } else if (!motion_allowed()) {
    ++stats_.refused;
  } else {
    ++stats_.commands;
    motion_ = clockwise ? Mode::PIVOT_RIGHT : Mode::PIVOT_LEFT;
    speed_ = cfg::PIVOT_PWM;
    pivot_goal_set_ = c.arg != 0;
    pivot_goal_ = yaw_ + (clockwise ? c.arg : -c.arg) * cfg::YAW_DEGREE;
  }
}

void BaseCore::on_unlock(const Command& c) {
  if (c.arg < 0 || c.arg > cfg::UNLOCK_CODE_MAX) {
    ++stats_.bad_arguments;
    return;
  }
  ++stats_.commands;
  halt();
  if (!delivery_) {  // a repeat (the brain re-sends it) leaves the LCD's stars alone
    delivery_ = true;
    lcd_message(LCD_ENTER_CODE, lcd_);
  }
}

void BaseCore::on_servo(const Command& c) {
  const bool opening = c.action == wire::OPEN_SERVO;
  if (c.arg < 0 || c.arg > 180) {
    ++stats_.bad_arguments;
    return;
  }
  if (opening && !delivery_) {  // the hatch opens only in delivery mode
    ++stats_.refused;
    return;
  }
  ++stats_.commands;
  if (opening) {
    servo_deg_ = c.arg ? uint8_t(c.arg) : cfg::SERVO_UNLOCKED_DEG;
  } else {
    servo_deg_ = c.arg ? uint8_t(c.arg) : cfg::SERVO_LOCKED_DEG;
    delivery_ = false;
  }
  hatch_open_ = opening;
}

void BaseCore::on_lcd(const Command& c) {
  if (lcd_message(c.arg, lcd_)) ++stats_.commands;
  else ++stats_.bad_arguments;
}

// -- behaviour -----------------------------------------------------------------------------------

void BaseCore::halt() {  // emergency stop: both wheels to 0 at once, no ramp
  motion_ = Mode::STOPPED;
  pivot_goal_set_ = false;
  left_ = right_ = 0;
  ramping_ = false;
}

void BaseCore::event(wire::Event e) {
  if (event_count_ == cfg::EVENT_QUEUE) {  // full: the oldest goes
    event_head_ = uint8_t((event_head_ + 1) % cfg::EVENT_QUEUE);
    --event_count_;
  }
  events_[(event_head_ + event_count_) % cfg::EVENT_QUEUE] = {e, cfg::EVENT_REPEATS};
  ++event_count_;
}

// The robot moves at the mean of its wheels' speeds, by the calibrated PWM model.
static int32_t wheel_um_s(int16_t pwm) {
  const int16_t duty = pwm < 0 ? -pwm : pwm;
  if (duty <= cfg::DEAD_PWM) return 0;
  const int32_t speed = cfg::FULL_SPEED_UM_S * (duty - cfg::DEAD_PWM) / (255 - cfg::DEAD_PWM);
  return pwm > 0 ? speed : -speed;
}

void BaseCore::integrate(uint32_t dt_us, int16_t gyro_raw) {
  if (samples_ < cfg::CALIBRATION_SAMPLES) {
    if (!imu_missing_) {
      ++samples_;
      sample_sum_ += gyro_raw;
    }
  } else {
    const int32_t rate = int32_t(gyro_raw) * cfg::CALIBRATION_SAMPLES - sample_sum_;
    turn_ = (rate < 0 ? -rate : rate) >= cfg::GYRO_DEAD_BAND ? rate : 0;
    yaw_ += int64_t(turn_) * dt_us;
  }
  if (left_ || right_) odometry_ += int64_t(wheel_um_s(left_) + wheel_um_s(right_)) * dt_us;
}

void BaseCore::safety(uint32_t now_us, uint8_t front, uint8_t back, uint8_t side, bool button) {
  if (motion_ == Mode::FORWARD && front < cfg::FRONT_STOP_CM) {
    front_hold_ = true;
    obstacle_stop();
  } else if (motion_ == Mode::BACKWARD && back < cfg::BACK_STOP_CM) {
    back_hold_ = true;
    obstacle_stop();
  } else if ((motion_ == Mode::FORWARD || motion_ == Mode::BACKWARD) && side < cfg::SIDE_STOP_CM) {
    side_hold_ = true;  // a wall met at a shallow angle, unseen by the front and back cones
    obstacle_stop();
  }
  if (!watchdog_tripped_ && now_us - last_packet_ >= cfg::WATCHDOG_US) {
    watchdog_tripped_ = true;
    ++stats_.watchdog_trips;
    halt();
  }
  if (pivot_goal_set_ && (motion_ == Mode::PIVOT_RIGHT ? yaw_ >= pivot_goal_ : yaw_ <= pivot_goal_)) halt();
  if (delivery_ && hatch_open_ && !button) {
    delivery_ = hatch_open_ = false;
    servo_deg_ = cfg::SERVO_LOCKED_DEG;
    lcd_message(LCD_ENJOY, lcd_);
    event(wire::EVENT_HATCH_OPENED);
  }
}

void BaseCore::obstacle_stop() {
  halt();
  ++stats_.obstacle_stops;
  lcd_message(LCD_OBSTACLE, lcd_);
  event(wire::EVENT_OBSTACLE);
}

void BaseCore::targets(uint32_t now_us, const Sensors& s, int16_t& left, int16_t& right) {
  const int16_t speed = speed_;
  switch (motion_) {
    case Mode::FORWARD: {
      const uint8_t l = s.left_cm < cfg::SENSOR_MAX_CM ? s.left_cm : cfg::SENSOR_MAX_CM;
      const uint8_t r = s.right_cm < cfg::SENSOR_MAX_CM ? s.right_cm : cfg::SENSOR_MAX_CM;
      const int16_t steer = centering_.update(now_us, l, r, turn_, speed_);
      left = steer > 0 ? int16_t(speed - steer) : speed;
      right = steer > 0 ? speed : int16_t(speed + steer);
      return;
    }
    case Mode::BACKWARD: left = right = int16_t(-speed); return;
    case Mode::PIVOT_LEFT: left = int16_t(-speed); right = speed; return;
    case Mode::PIVOT_RIGHT: left = speed; right = int16_t(-speed); return;
    default: left = right = 0; return;
  }
}

// One ramp step of a wheel's signed PWM; a wheel changing direction passes through 0 first.
static int16_t ramp_step(int16_t current, int16_t target) {
  const int16_t goal = (current && (target == 0 || (current > 0) != (target > 0))) ? 0 : target;
  if (goal > current) return current + cfg::RAMP_STEP_PWM < goal ? int16_t(current + cfg::RAMP_STEP_PWM) : goal;
  return current - cfg::RAMP_STEP_PWM > goal ? int16_t(current - cfg::RAMP_STEP_PWM) : goal;
}

void BaseCore::drive_wheels(uint32_t now_us, const Sensors& s) {
  targets(now_us, s, left_target_, right_target_);
  if (left_ == left_target_ && right_ == right_target_) {
    ramping_ = false;
    if (int32_t(now_us - next_step_) > 0) next_step_ = now_us;  // never stale across the clock's wrap
    return;
  }
  uint32_t due = next_step_;
  if (!ramping_ && int32_t(now_us - due) > 0) due = now_us;
  while (int32_t(now_us - due) >= 0 && (left_ != left_target_ || right_ != right_target_)) {
    left_ = ramp_step(left_, left_target_);
    right_ = ramp_step(right_, right_target_);
    due += cfg::RAMP_PERIOD_US;
  }
  next_step_ = due;
  ramping_ = left_ != left_target_ || right_ != right_target_;
}

void BaseCore::telemetry(const Sensors& s, uint8_t front, uint8_t back, Actuators& out) {
  uint8_t ev = wire::EVENT_NONE;
  if (event_count_) {
    Pending& pending = events_[event_head_];
    ev = pending.event;
    if (--pending.left == 0) {
      event_head_ = uint8_t((event_head_ + 1) % cfg::EVENT_QUEUE);
      --event_count_;
    }
  }
  int64_t whole = odometry_ / cfg::ODOMETRY_CM;  // toward zero: the remainder waits for the next packet
  whole = whole < -128 ? -128 : (whole > 127 ? 127 : whole);
  odometry_ -= whole * cfg::ODOMETRY_CM;
  const int8_t delta = int8_t(whole);
  odometer_ = uint8_t(odometer_ + uint8_t(delta));
  const int64_t yaw_deg = floor_div(yaw_ + cfg::YAW_DEGREE / 2, cfg::YAW_DEGREE);
  wire::TelemetryFields t;
  t.left = s.left_cm < cfg::SENSOR_MAX_CM ? s.left_cm : cfg::SENSOR_MAX_CM;
  t.right = s.right_cm < cfg::SENSOR_MAX_CM ? s.right_cm : cfg::SENSOR_MAX_CM;
  t.front = front;
  t.back = back;
  t.imu_deg = int16_t(uint16_t(uint64_t(yaw_deg) & 0xFFFF));
  t.button = s.button ? 1 : 0;
  t.event = ev;
  t.distance = checked_form_ ? odometer_ : uint8_t(delta);
  t.battery = s.battery_pct;
  wire::encode_telemetry(t, checked_form_, out.tx);
  out.tx_length = wire::TELEMETRY_SIZE;
}
