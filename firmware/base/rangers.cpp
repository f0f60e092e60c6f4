// Rangers: a 5 us trigger pulse on the signal pin, then the pin's pin-change interrupt times the
// echo (58 us per cm, to the nearest cm). No echo by the end of the ranger's 12.5 ms slot reads as
// 200 cm.
#include "rangers.h"

#include <Arduino.h>

#include "core/config.h"
#include "pins.h"

namespace rangers {

static const uint8_t PINS[4] = {ULTRASONIC_LEFT, ULTRASONIC_RIGHT, ULTRASONIC_FRONT, ULTRASONIC_BACK};
constexpr uint32_t SLOT_US = 12500;
constexpr uint32_t US_PER_CM = 58;

enum : uint8_t { WAITING, ECHO, DONE };
static volatile uint8_t state = DONE;
static volatile uint32_t rise_us, width_us;
static volatile uint8_t current = 0;  // the ranger being read (the interrupt reads it too)
static uint32_t slot_start;
static uint8_t distances[4] = {cfg::SENSOR_MAX_CM, cfg::SENSOR_MAX_CM, cfg::SENSOR_MAX_CM, cfg::SENSOR_MAX_CM};

static void listen(uint8_t pin, bool on) {
  volatile uint8_t* mask = digitalPinToPCMSK(pin);
  if (on) *mask |= _BV(digitalPinToPCMSKbit(pin));
  else *mask &= uint8_t(~_BV(digitalPinToPCMSKbit(pin)));
}

static void trigger(uint8_t pin) {
  state = WAITING;
  pinMode(pin, OUTPUT);
  digitalWrite(pin, HIGH);
  delayMicroseconds(5);
  digitalWrite(pin, LOW);
  pinMode(pin, INPUT);
  listen(pin, true);
}

void begin() {
  for (uint8_t pin : PINS) {
    digitalWrite(pin, LOW);
    pinMode(pin, INPUT);
    *digitalPinToPCICR(pin) |= _BV(digitalPinToPCICRbit(pin));
  }
  slot_start = micros();
  trigger(PINS[current]);
}

void poll(uint32_t now_us) {
  if (now_us - slot_start < SLOT_US) return;
  const uint8_t pin = PINS[current];
  listen(pin, false);
  uint32_t cm = cfg::SENSOR_MAX_CM;
  if (state == DONE) {
    noInterrupts();
    cm = (width_us + US_PER_CM / 2) / US_PER_CM;  // to the nearest cm: micros()' 4 us steps can shorten it
    interrupts();
    if (cm > cfg::SENSOR_MAX_CM) cm = cfg::SENSOR_MAX_CM;
  }
  distances[current] = uint8_t(cm);
  current = uint8_t((current + 1) % 4);
  slot_start = now_us;
  trigger(PINS[current]);
}

void read(uint8_t cm[4]) {
  for (uint8_t i = 0; i < 4; ++i) cm[i] = distances[i];
}

static void on_change() {
  const bool high = digitalRead(PINS[current]) == HIGH;
  if (high && state == WAITING) {
    rise_us = micros();
    state = ECHO;
  } else if (!high && state == ECHO) {
    width_us = micros() - rise_us;
    state = DONE;
  }
}

}  // namespace rangers

ISR(PCINT0_vect) { rangers::on_change(); }
ISR(PCINT1_vect) { rangers::on_change(); }
ISR(PCINT2_vect) { rangers::on_change(); }
