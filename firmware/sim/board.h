/* The Uno board around the ATmega328P as docs/hardware.md and BOARD.md describe it: what the
 * harness models (rangers, IMU, LCD backpack, servo, motor shield, button, battery, UART). */
#ifndef RDSIM_BOARD_H
#define RDSIM_BOARD_H

#include <stdint.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_irq.h>

#define F_CPU_HZ 16000000u
#define NO_ECHO_CM 200        /* past this the ranger answers nothing */
#define UART_QUEUE 4096       /* bytes waiting for the AVR's receiver */
#define TX_MAX 8192           /* bytes sent by the AVR between two reports */

typedef struct ranger {       /* a 3-wire PING)))-style ranger on one pin of port D */
	int pin;                  /* PD bit */
	int cm;                   /* distance the world says; > NO_ECHO_CM = no echo */
	int level;                /* the level the AVR drives while the pin is an output */
	avr_cycle_count_t rise;   /* when the trigger went high */
	avr_irq_t *irq;
	uint32_t triggers, short_triggers;
	struct board *board;
} ranger_t;

typedef struct hd44780 {      /* the LCD controller, as far as the firmware can see it */
	int four_bit, have_high, cgram, inc, display_on;
	uint8_t high, addr, ddram[0x80];
	avr_cycle_count_t busy_until;
	uint32_t busy_violations;
} hd44780_t;

typedef struct board {
	avr_t *avr;
	ranger_t rangers[4];       /* left, right, front, back */
	/* IMU (MPU6050 at 0x68) */
	int imu_present;
	int16_t gyro_z;            /* raw at +-250 deg/s (131 LSB per deg/s) */
	uint8_t mpu[128], mpu_ptr;
	int mpu_first;             /* the next written byte is the register pointer */
	/* LCD backpack (PCF8574 at 0x27) */
	uint8_t pcf_port;
	hd44780_t lcd;
	/* the TWI transaction under way */
	uint8_t twi_addr;          /* 7-bit address selected, 0 = none */
	uint32_t twi_nacks;
	/* servo on PB2 = OC1B */
	int servo_level;
	avr_cycle_count_t servo_rise, servo_width, servo_last;
	/* UART0 */
	avr_irq_t *uart_in;
	int uart_xoff;
	uint8_t rxq[UART_QUEUE];
	unsigned rxq_head, rxq_len;
	uint8_t tx[TX_MAX];
	unsigned tx_len;
	uint32_t tx_dropped;
	int pty_fd;                /* -1: UART bytes go through the control protocol */
	/* payload button (PC0) and battery (ADC1) */
	int button;                /* 1 = tray present = pin LOW */
	int battery_mv;
} board_t;

void board_init(board_t *b, avr_t *avr);
void board_set_button(board_t *b, int present);
void board_set_battery(board_t *b, int millivolts);
void board_uart_feed(board_t *b, const uint8_t *data, unsigned len);
void board_report(board_t *b, char *out, unsigned size);

void i2c_init(board_t *b);
void timers_fix(avr_t *avr);
void lcd_lines(const hd44780_t *lcd, uint8_t line1[16], uint8_t line2[16]);

#endif
