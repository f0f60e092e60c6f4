// boardtest: drives every device of the Uno board (BOARD.md) on command over the UART, so the
// harness's models can be checked against the datasheets' behaviour; not R.D's firmware.
//   e B: answer B+1        p I: ping ranger I, print its echo in us    g: gyro Z raw
//   w: WHO_AM_I            s LO HI: servo pulse in us                  m L R F: motor PWM, flags
//   l ROW 16 chars: LCD    b: payload pin level    a: ADC1    t: millis    z: toggle sleeping
#include <Wire.h>
#include <avr/sleep.h>

static const uint8_t RANGER[4] = {4, 5, 6, 7};  // left, right, front, back
static const uint8_t LCD = 0x27, MPU = 0x68;
static const uint8_t BACKLIGHT = 0x08, EN = 0x04, RS = 0x01;
static bool sleepy = false;

static void pcf(uint8_t v) { Wire.beginTransmission(LCD); Wire.write(v); Wire.endTransmission(); }
static void nibble(uint8_t n, uint8_t rs) { uint8_t v = (n << 4) | rs | BACKLIGHT; pcf(v | EN); pcf(v); }
static void lcd_byte(uint8_t b, uint8_t rs) { nibble(b >> 4, rs); nibble(b & 15, rs); delayMicroseconds(50); }
static void lcd_cmd(uint8_t c) { lcd_byte(c, 0); if (c < 4) delay(2); }

static void mpu_write(uint8_t reg, uint8_t v) {
  Wire.beginTransmission(MPU); Wire.write(reg); Wire.write(v); Wire.endTransmission();
}

static int mpu_read(uint8_t reg, uint8_t n, uint8_t *out) {
  Wire.beginTransmission(MPU); Wire.write(reg);
  if (Wire.endTransmission(false) != 0) return 0;
  if (Wire.requestFrom(MPU, n) != n) return 0;
  for (uint8_t i = 0; i < n; i++) out[i] = Wire.read();
  return 1;
}

static int next() {
  while (!Serial.available()) {}
  return Serial.read();
}

static void ping(uint8_t i) {
  uint8_t pin = RANGER[i];
  pinMode(pin, OUTPUT); digitalWrite(pin, LOW); delayMicroseconds(2);
  digitalWrite(pin, HIGH); delayMicroseconds(5); digitalWrite(pin, LOW);
  pinMode(pin, INPUT);
  unsigned long us = pulseIn(pin, HIGH, 25000UL);
  Serial.print("P "); Serial.print(i); Serial.print(' '); Serial.println(us);
}

void setup() {
  Serial.begin(115200);
  Wire.begin();
  pinMode(A0, INPUT_PULLUP);
  static const uint8_t MOTOR_PINS[] = {3, 8, 9, 11, 12, 13};
  for (uint8_t p : MOTOR_PINS) pinMode(p, OUTPUT);
  pinMode(10, OUTPUT);  // Timer1 mode 14 (fast PWM, TOP = ICR1), clk/8: 0.5 us a count, 20 ms
  TCCR1A = _BV(COM1B1) | _BV(WGM11);
  TCCR1B = _BV(WGM13) | _BV(WGM12) | _BV(CS11);
  ICR1 = 39999;
  OCR1B = 1000;
  mpu_write(0x6B, 0);
  mpu_write(0x1B, 0);
  delay(50);
  lcd_cmd(0x33); lcd_cmd(0x32); lcd_cmd(0x28); lcd_cmd(0x0C); lcd_cmd(0x06); lcd_cmd(0x01);
  for (const char *s = "boardtest"; *s; s++) lcd_byte(*s, RS);
  Serial.println("READY");
}

void loop() {
  if (!Serial.available()) {
    if (sleepy) { set_sleep_mode(SLEEP_MODE_IDLE); sleep_mode(); }
    return;
  }
  uint8_t buf[16];
  switch (Serial.read()) {
    case 'e': Serial.write((uint8_t)(next() + 1)); break;
    case 'p': ping(next() & 3); break;
    case 'g': {
      int16_t z = mpu_read(0x47, 2, buf) ? (int16_t)((buf[0] << 8) | buf[1]) : -32768;
      Serial.print("G "); Serial.println(z); break;
    }
    case 'w': Serial.print("W "); Serial.println(mpu_read(0x75, 1, buf) ? buf[0] : 255); break;
    case 's': { uint16_t lo = next(), us = lo | (next() << 8); OCR1B = us * 2; Serial.println("S"); break; }
    case 'm': {
      uint8_t l = next(), r = next(), f = next();
      analogWrite(3, l); analogWrite(11, r);
      digitalWrite(12, f & 1); digitalWrite(13, (f >> 1) & 1);
      digitalWrite(9, (f >> 2) & 1); digitalWrite(8, (f >> 3) & 1);
      Serial.println("M"); break;
    }
    case 'l': {
      uint8_t row = next();
      for (uint8_t i = 0; i < 16; i++) buf[i] = next();
      lcd_cmd(0x80 | (row ? 0x40 : 0));
      for (uint8_t i = 0; i < 16; i++) lcd_byte(buf[i], RS);
      Serial.println("L"); break;
    }
    case 'b': Serial.print("B "); Serial.println(digitalRead(A0)); break;
    case 'a': Serial.print("A "); Serial.println(analogRead(A1)); break;
    case 't': Serial.print("T "); Serial.println(millis()); break;
    case 'z': sleepy = !sleepy; Serial.print("Z "); Serial.println(sleepy); break;
  }
}
