// The core's tick timed on the ATmega328P itself: Timer1 counts CPU cycles (prescaler 1) around each
// call, for 12 ms ticks of core time through the regimes that cost the most, and the figures go out
// on the UART as text, one line a regime. Runs on an Uno or in simavr (bench/firmware.py).
#include <avr/interrupt.h>
#include <avr/io.h>
#include <avr/sleep.h>
#include <stdint.h>
#include <stdio.h>

#include "../core/base.h"

static int put(char c, FILE*) {
  while (!(UCSR0A & _BV(UDRE0))) {
  }
  UDR0 = uint8_t(c);
  return 0;
}
static FILE uart_out;

static BaseCore core;
static Actuators out;
static uint32_t now_us = 0;
constexpr uint32_t TICK_US = 12000;

static uint8_t command(uint8_t* at, uint8_t action, int32_t arg) {
  at[0] = wire::COMMAND_HEADER;
  at[1] = action;
  for (uint8_t i = 0; i < 4; ++i) at[2 + i] = uint8_t(uint32_t(arg) >> (8 * i));
  return wire::COMMAND_SIZE;
}

// One tick, timed: CPU cycles of BaseCore::tick alone.
static uint32_t timed_tick(const uint8_t* rx, uint8_t count, const Sensors& s) {
  TCCR1B = 0;
  TCNT1 = 0;
  TIFR1 = _BV(TOV1);
  TCCR1B = _BV(CS10);
  core.tick(now_us, rx, count, s, out);
  const uint16_t cycles = TCNT1;
  TCCR1B = 0;
  now_us += TICK_US;
  return (TIFR1 & _BV(TOV1)) ? cycles + 65536UL : cycles;
}

struct Figures { uint32_t ticks, worst, total; };

static void report(const char* name, const Figures& f) {
  printf("%s ticks %lu worst %lu mean %lu\n", name, (unsigned long)f.ticks, (unsigned long)f.worst,
         (unsigned long)(f.total / (f.ticks ? f.ticks : 1)));
}

static void add(Figures& f, uint32_t cycles) {
  ++f.ticks;
  f.total += cycles;
  if (cycles > f.worst) f.worst = cycles;
}

int main() {
  UBRR0 = 16;  // 115200 baud with U2X at 16 MHz
  UCSR0A = _BV(U2X0);
  UCSR0B = _BV(TXEN0);
  UCSR0C = _BV(UCSZ01) | _BV(UCSZ00);
  fdev_setup_stream(&uart_out, put, nullptr, _FDEV_SETUP_WRITE);
  stdout = &uart_out;

  uint8_t rx[64];
  Sensors s = {80, 80, 200, 200, 40, 1, 87};
  Figures calibrating = {}, cruising = {}, burst = {}, pivoting = {}, obstacle = {}, all = {};
  for (uint16_t i = 0; i < 500; ++i) add(calibrating, timed_tick(rx, command(rx, wire::HEARTBEAT, 0), s));
  // cruising with the centering law at work: tracking, intersections, a close wall, the gyro turning
  static const uint8_t sides[][2] = {{60, 100}, {120, 40}, {200, 60}, {10, 90}, {90, 12}, {200, 200}, {80, 84}};
  add(cruising, timed_tick(rx, command(rx, wire::FWD, 0), s));
  for (uint16_t i = 0; i < 700; ++i) {
    s.left_cm = uint8_t(sides[(i / 100) % 7][0] + i % 5);
    s.right_cm = uint8_t(sides[(i / 100) % 7][1] - i % 3);
    s.gyro_z_raw = int16_t(40 + (i % 40) * 60 - 1200);
    add(cruising, timed_tick(rx, (i % 200) ? 0 : command(rx, wire::HEARTBEAT, 0), s));
  }
  // a full UART buffer each tick: ten packets (FWD and BACK alternating, ramps reversing) and garbage
  for (uint16_t i = 0; i < 300; ++i) {
    uint8_t n = 0;
    while (n + wire::COMMAND_SIZE <= 60) n += command(rx + n, (i + n) % 2 ? wire::FWD : wire::BACK, 255);
    while (n < 64) rx[n++] = 0xAA;
    add(burst, timed_tick(rx, n, s));
  }
  add(pivoting, timed_tick(rx, command(rx, wire::RIGHT, 360), s));
  for (uint16_t i = 0; i < 300; ++i) {
    s.gyro_z_raw = int16_t(-12000 + (i % 7) * 100);
    add(pivoting, timed_tick(rx, (i % 100) ? 0 : command(rx, wire::LEFT, 0), s));
  }
  for (uint16_t i = 0; i < 300; ++i) {  // forward into an obstacle, again and again: events queue up
    s.front_cm = (i % 2) ? 10 : 100;
    add(obstacle, timed_tick(rx, (i % 2) ? 0 : command(rx, wire::FWD, 200), s));
  }
  const Figures* regimes[] = {&calibrating, &cruising, &burst, &pivoting, &obstacle};
  for (const Figures* f : regimes) {
    all.ticks += f->ticks;
    all.total += f->total;
    if (f->worst > all.worst) all.worst = f->worst;
  }
  report("calibrating", calibrating);
  report("cruising", cruising);
  report("burst", burst);
  report("pivoting", pivoting);
  report("obstacle", obstacle);
  report("all", all);
  printf("done\n");
  while (!(UCSR0A & _BV(TXC0))) {
  }
  cli();
  sleep_enable();
  sleep_cpu();  // simavr ends the run here: sleeping with interrupts off
}
