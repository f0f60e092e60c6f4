// The base's pinout (the Arduino Uno with the Motor Shield R3): one table, the names of
// rdbot.base.pins.Pinout in upper case. docs/hardware.md's wiring table is generated from this
// file (one `constexpr` a line: name, value, then what is wired there).
#pragma once
#include <Arduino.h>

constexpr uint8_t MOTOR_LEFT_DIR = 12;     // shield channel A direction (HIGH = forward)
constexpr uint8_t MOTOR_RIGHT_DIR = 13;    // shield channel B direction (HIGH = forward)
constexpr uint8_t MOTOR_LEFT_PWM = 3;      // shield channel A speed: Timer2 OC2B
constexpr uint8_t MOTOR_RIGHT_PWM = 11;    // shield channel B speed: Timer2 OC2A
constexpr uint8_t MOTOR_LEFT_BRAKE = 9;    // shield channel A brake (HIGH = brake)
constexpr uint8_t MOTOR_RIGHT_BRAKE = 8;   // shield channel B brake (HIGH = brake)
constexpr uint8_t ULTRASONIC_LEFT = 4;     // left ranger's signal pin (3-wire, trigger and echo)
constexpr uint8_t ULTRASONIC_RIGHT = 5;    // right ranger's signal pin
constexpr uint8_t ULTRASONIC_FRONT = 6;    // front ranger's signal pin
constexpr uint8_t ULTRASONIC_BACK = 7;     // back ranger's signal pin
constexpr uint8_t SERVO = 10;              // MG90S hatch servo signal: Timer1 OC1B
constexpr uint8_t PAYLOAD_BUTTON = A0;     // tray button to GND (internal pull-up; LOW = tray present)
constexpr uint8_t BATTERY_SENSE = A1;      // battery divider midpoint (ratio: core/config.h)
constexpr uint8_t LCD_I2C_ADDRESS = 0x27;  // 16x2 LCD's PCF8574 backpack on SDA A4 / SCL A5
constexpr uint8_t IMU_I2C_ADDRESS = 0x68;  // MPU6050 on SDA A4 / SCL A5 (AD0 to GND)

// The PWM outputs are fixed by the timers that drive them.
static_assert(MOTOR_LEFT_PWM == 3 && MOTOR_RIGHT_PWM == 11, "motor PWM runs on Timer2's OC2B (D3) and OC2A (D11)");
static_assert(SERVO == 10, "the servo pulse runs on Timer1's OC1B (D10)");
