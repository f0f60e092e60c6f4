/* The TWI bus: an MPU6050 at 0x68 (the registers the firmware reads, gyro Z from outside) and a
 * PCF8574 at 0x27 driving an HD44780 16x2 LCD in 4-bit mode (P0 RS, P1 RW, P2 EN, P3 backlight,
 * P4-P7 D4-D7), decoded back to the display's two lines. */
#include <string.h>
#include <simavr/avr_twi.h>
#include "board.h"

#define MPU_ADDR 0x68
#define PCF_ADDR 0x27
#define MPU_GYRO_CONFIG 0x1B
#define MPU_GYRO_ZOUT_H 0x47
#define MPU_GYRO_ZOUT_L 0x48
#define MPU_PWR_MGMT_1 0x6B
#define MPU_WHO_AM_I 0x75
#define MPU_SLEEP 0x40
#define MPU_DEVICE_RESET 0x80

#define PCF_RS 0x01
#define PCF_RW 0x02
#define PCF_EN 0x04

#define CYCLES_PER_US (F_CPU_HZ / 1000000)
#define LCD_CMD_US 37      /* HD44780 datasheet: most instructions and data writes */
#define LCD_CLEAR_US 1520  /* clear display and return home */

static avr_irq_t *twi_in;

/* -- MPU6050 -------------------------------------------------------------------------------- */

static void mpu_reset(board_t *b)
{
	memset(b->mpu, 0, sizeof(b->mpu));
	b->mpu[MPU_PWR_MGMT_1] = MPU_SLEEP;  /* datasheet: it powers up asleep */
	b->mpu[MPU_WHO_AM_I] = MPU_ADDR;
}

static uint8_t mpu_read(board_t *b, uint8_t reg)
{
	if (reg == MPU_GYRO_ZOUT_H || reg == MPU_GYRO_ZOUT_L) {
		if (b->mpu[MPU_PWR_MGMT_1] & MPU_SLEEP)
			return 0;  /* asleep: the sensor registers were never updated */
		int fs_sel = (b->mpu[MPU_GYRO_CONFIG] >> 3) & 3;  /* +-250, 500, 1000, 2000 deg/s */
		uint16_t raw = (uint16_t)(int16_t)(b->gyro_z / (1 << fs_sel));
		return reg == MPU_GYRO_ZOUT_H ? raw >> 8 : raw & 0xFF;
	}
	return b->mpu[reg & 0x7F];
}

static void mpu_write(board_t *b, uint8_t reg, uint8_t value)
{
	reg &= 0x7F;
	if (reg == MPU_WHO_AM_I)
		return;  /* read-only */
	if (reg == MPU_PWR_MGMT_1 && (value & MPU_DEVICE_RESET)) {
		mpu_reset(b);
		return;
	}
	b->mpu[reg] = value;
}

/* -- HD44780 behind the PCF8574 ------------------------------------------------------------ */

static void lcd_advance(hd44780_t *lcd)
{
	uint8_t a = lcd->addr;
	if (lcd->inc)  /* two-line mode: DDRAM 0x00-0x27 then 0x40-0x67 */
		a = a == 0x27 ? 0x40 : a == 0x67 ? 0x00 : a + 1;
	else
		a = a == 0x00 ? 0x67 : a == 0x40 ? 0x27 : a - 1;
	lcd->addr = a;
}

static void lcd_execute(board_t *b, int rs, uint8_t value)
{
	hd44780_t *lcd = &b->lcd;
	avr_cycle_count_t now = b->avr->cycle;
	if (now < lcd->busy_until)
		lcd->busy_violations++;  /* a real HD44780 would ignore it, or worse */
	unsigned busy_us = LCD_CMD_US;
	if (rs) {
		if (!lcd->cgram) {
			lcd->ddram[lcd->addr & 0x7F] = value;
			lcd_advance(lcd);
		}
	} else if (value & 0x80) {
		lcd->cgram = 0;
		lcd->addr = value & 0x7F;
	} else if (value & 0x40) {
		lcd->cgram = 1;
	} else if (value & 0x20) {
		lcd->four_bit = !(value & 0x10);
		lcd->have_high = 0;
	} else if (value & 0x10) {
		if (!(value & 0x08)) {  /* cursor move (a display shift is not modelled) */
			int inc = lcd->inc;
			lcd->inc = (value & 0x04) != 0;
			lcd_advance(lcd);
			lcd->inc = inc;
		}
	} else if (value & 0x08) {
		lcd->display_on = (value & 0x04) != 0;
	} else if (value & 0x04) {
		lcd->inc = (value & 0x02) != 0;
	} else if (value & 0x02) {
		lcd->addr = 0;
		busy_us = LCD_CLEAR_US;
	} else if (value & 0x01) {
		memset(lcd->ddram, ' ', sizeof(lcd->ddram));
		lcd->addr = 0;
		lcd->inc = 1;
		busy_us = LCD_CLEAR_US;
	}
	lcd->busy_until = now + (avr_cycle_count_t)busy_us * CYCLES_PER_US;
}

static void pcf_write(board_t *b, uint8_t port)
{
	uint8_t old = b->pcf_port;
	b->pcf_port = port;
	if (!((old & PCF_EN) && !(port & PCF_EN)) || (old & PCF_RW))
		return;  /* the HD44780 latches on EN's falling edge, writes only */
	hd44780_t *lcd = &b->lcd;
	uint8_t nibble = old >> 4;  /* the data lines as they were while EN was high */
	int rs = old & PCF_RS;
	if (!lcd->four_bit) {  /* 8-bit mode, D0-D3 not wired: they read 0 */
		lcd_execute(b, rs, nibble << 4);
		return;
	}
	if (!lcd->have_high) {
		lcd->high = nibble;
		lcd->have_high = 1;
		return;
	}
	lcd->have_high = 0;
	lcd_execute(b, rs, (lcd->high << 4) | nibble);
}

void lcd_lines(const hd44780_t *lcd, uint8_t line1[16], uint8_t line2[16])
{
	for (int i = 0; i < 16; i++) {
		line1[i] = lcd->display_on ? lcd->ddram[i] : ' ';
		line2[i] = lcd->display_on ? lcd->ddram[0x40 + i] : ' ';
	}
}

/* -- the bus ---------------------------------------------------------------------------------- */

static void ack(uint8_t addr)
{
	avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_ACK, addr, 1));
}

static void twi_out(avr_irq_t *irq, uint32_t value, void *param)
{
	board_t *b = param;
	avr_twi_msg_irq_t m = { .u.v = value };
	uint8_t sla = m.u.twi.addr;
	if (m.u.twi.msg & TWI_COND_STOP)
		b->twi_addr = 0;
	if (m.u.twi.msg & TWI_COND_START) {
		uint8_t addr = sla >> 1;
		b->twi_addr = 0;
		if ((addr == MPU_ADDR && b->imu_present) || addr == PCF_ADDR) {
			b->twi_addr = addr;
			b->mpu_first = 1;
			ack(sla);
		} else
			b->twi_nacks++;  /* nobody answers: the master sees a NACK */
	}
	if (!b->twi_addr)
		return;
	if (m.u.twi.msg & TWI_COND_WRITE) {
		ack(sla);
		if (b->twi_addr == PCF_ADDR)
			pcf_write(b, m.u.twi.data);
		else if (b->mpu_first) {
			b->mpu_ptr = m.u.twi.data & 0x7F;
			b->mpu_first = 0;
		} else
			mpu_write(b, b->mpu_ptr++, m.u.twi.data);
	}
	if (m.u.twi.msg & TWI_COND_READ) {
		uint8_t data = b->twi_addr == PCF_ADDR ? b->pcf_port : mpu_read(b, b->mpu_ptr++);
		b->mpu_ptr &= 0x7F;
		avr_raise_irq(twi_in, avr_twi_irq_msg(TWI_COND_READ, sla, data));
	}
}

void i2c_init(board_t *b)
{
	mpu_reset(b);
	memset(b->lcd.ddram, ' ', sizeof(b->lcd.ddram));
	b->lcd.inc = 1;
	b->pcf_port = 0xFF;  /* PCF8574 datasheet: the port powers up high */
	twi_in = avr_io_getirq(b->avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(b->avr, AVR_IOCTL_TWI_GETIRQ(0), TWI_IRQ_OUTPUT), twi_out, b);
}
