// R.D's base firmware (SPEC §2) for the Arduino Uno with the Motor Shield R3.
//
// A thin layer: each loop reads the UART and the sensors, hands them to the core (core/, plain
// C++ shared with the host build that the tests run against the Python base), and drives the
// pins with what it returns, then sleeps (SLEEP_MODE_IDLE) until Timer0's next tick or a received
// byte. Static memory only.
#include <Wire.h>
#include <avr/sleep.h>
#include <avr/wdt.h>

#include "board.h"
#include "core/base.h"
#include "core/battery.h"
#include "imu.h"
#include "lcd.h"
#include "rangers.h"

static BaseCore core;
static Actuators out;
static bool imu_ok;
static uint8_t battery_pct = 255;
static uint32_t next_battery_us;

void setup() {
  board::begin();
  Serial.begin(115200);
  Wire.begin();
  lcd::begin();
  imu_ok = imu::begin();
  if (!imu_ok) core.imu_missing();  // an LCD error, no calibration, no motion; telemetry still flows
  rangers::begin();
  next_battery_us = micros();
  wdt_enable(WDTO_500MS);  // a loop stuck half a second (an I2C bus hung) resets the Uno: the wheels stop
}

// Idle until micros() has moved on from `since` (Timer0's overflow, every 1.024 ms, wakes the AVR)
// or a byte is waiting. Other interrupts (a UART byte sent, a ranger's echo edge, TWI) wake it too
// and it sleeps again. Interrupts are off between the check and the sleep, and `sei` takes effect
// after the instruction that follows it, so a wake-up cannot slip in between and be missed.
static void idle_after(uint32_t since) {
  set_sleep_mode(SLEEP_MODE_IDLE);
  for (;;) {
    noInterrupts();
    if (Serial.available() > 0 || micros() - since >= 1000) break;
    sleep_enable();
    interrupts();
    sleep_cpu();
    sleep_disable();
  }
  interrupts();
}

void loop() {
  wdt_reset();
  const uint32_t now = micros();
  rangers::poll(now);
  if (int32_t(now - next_battery_us) >= 0) {  // 20 Hz, as the telemetry reports it
    battery_pct = battery_percent(board::battery_adc());
    next_battery_us = now + 50000;
  }
  uint8_t received[SERIAL_RX_BUFFER_SIZE];
  uint8_t count = 0;
  while (count < sizeof received && Serial.available() > 0) received[count++] = uint8_t(Serial.read());
  Sensors sensors;
  uint8_t cm[4];
  rangers::read(cm);
  sensors.left_cm = cm[0];
  sensors.right_cm = cm[1];
  sensors.front_cm = cm[2];
  sensors.back_cm = cm[3];
  sensors.gyro_z_raw = imu_ok ? imu::gyro_z() : 0;
  sensors.button = board::tray_present();
  sensors.battery_pct = battery_pct;
  core.tick(now, received, count, sensors, out);
  if (out.tx_length) Serial.write(out.tx, out.tx_length);
  board::drive(out.left, out.right);
  board::servo(out.servo_deg);
  lcd::update(out.lcd);
  idle_after(now);
}
