// Motor shield, servo, button and battery on the Uno's registers and pins (BOARD: Timer2 fast PWM
// for the wheels, Timer1 at 50 Hz for the servo).
#include "board.h"

#include <Arduino.h>

#include "pins.h"

namespace board {

void begin() {
  static const uint8_t outputs[] = {MOTOR_LEFT_DIR, MOTOR_RIGHT_DIR, MOTOR_LEFT_PWM, MOTOR_RIGHT_PWM,
                                    MOTOR_LEFT_BRAKE, MOTOR_RIGHT_BRAKE, SERVO};
  for (uint8_t pin : outputs) {
    digitalWrite(pin, LOW);
    pinMode(pin, OUTPUT);
  }
  digitalWrite(MOTOR_LEFT_BRAKE, HIGH);
  digitalWrite(MOTOR_RIGHT_BRAKE, HIGH);
  // Timer2: fast PWM, prescaler 64 (976 Hz); OC2A/OC2B connected while their duty is not 0
  TCCR2A = _BV(WGM21) | _BV(WGM20);
  TCCR2B = _BV(CS22);
  OCR2A = OCR2B = 0;
  // Timer1: fast PWM with TOP = ICR1, prescaler 8: 0.5 us a count, 20 ms a period; OC1B non-inverting
  TCCR1A = _BV(COM1B1) | _BV(WGM11);
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
  ICR1 = 39999;
  pinMode(PAYLOAD_BUTTON, INPUT_PULLUP);
}

static void wheel(const WheelOut& w, uint8_t dir_pin, uint8_t brake_pin, volatile uint8_t& ocr, uint8_t com) {
  digitalWrite(dir_pin, w.forward ? HIGH : LOW);
  digitalWrite(brake_pin, w.brake ? HIGH : LOW);
  ocr = w.pwm;
  if (w.pwm) TCCR2A |= com;
  else TCCR2A &= uint8_t(~com);  // duty 0: the pin is held LOW (fast PWM would still spike)
}

void drive(const WheelOut& left, const WheelOut& right) {
  wheel(left, MOTOR_LEFT_DIR, MOTOR_LEFT_BRAKE, OCR2B, _BV(COM2B1));
  wheel(right, MOTOR_RIGHT_DIR, MOTOR_RIGHT_BRAKE, OCR2A, _BV(COM2A1));
}

void servo(uint8_t deg) {
  const uint32_t pulse_us = 500 + uint32_t(deg > 180 ? 180 : deg) * 2000 / 180;
  OCR1B = uint16_t(pulse_us * 2);
}

bool tray_present() { return digitalRead(PAYLOAD_BUTTON) == LOW; }

uint16_t battery_adc() {
  // Discharge the pin first: a divider pulls it straight back, a pin with nothing fitted stays near
  // 0 V, so "no divider" reads below the floor instead of floating noise.
  pinMode(BATTERY_SENSE, OUTPUT);
  digitalWrite(BATTERY_SENSE, LOW);
  delayMicroseconds(10);
  pinMode(BATTERY_SENSE, INPUT);
  return uint16_t(analogRead(BATTERY_SENSE));
}

}  // namespace board
