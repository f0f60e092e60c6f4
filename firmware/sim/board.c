/* The Uno board's pins: four one-pin rangers on PD4-PD7, the servo's pulse on PB2 (OC1B), the
 * motor shield's PWM (Timer2) and direction/brake pins, the payload button on PC0, the battery
 * divider on ADC1, and UART0; and the one-line report of every actuator. */
#include <stdio.h>
#include <string.h>
#include <unistd.h>
#include <errno.h>
#include <simavr/avr_ioport.h>
#include <simavr/avr_adc.h>
#include <simavr/avr_uart.h>
#include <simavr/sim_cycle_timers.h>
#include "board.h"

#define HOLDOFF_US 750        /* PING))) datasheet: echo starts 750 us after the trigger */
#define US_PER_CM 58          /* round trip of sound, 2 x 29 us per cm */
#define MIN_TRIGGER_CYCLES (2 * (F_CPU_HZ / 1000000))  /* PING))): trigger pulse >= 2 us */

/* ATmega328P data addresses of the registers read for the report */
#define R_PORTB 0x25
#define R_DDRB 0x24
#define R_PORTD 0x2B
#define R_DDRD 0x2A
#define R_TCCR2A 0xB0
#define R_OCR2A 0xB3
#define R_OCR2B 0xB4
#define R_TCCR1A 0x80
#define R_TCCR1B 0x81
#define R_ICR1L 0x86
#define R_OCR1AL 0x88
#define R_OCR1BL 0x8A

static int port_bit(avr_t *avr, int port, int ddr, int bit)
{
	return (avr->data[ddr] >> bit) & (avr->data[port] >> bit) & 1;
}

/* -- rangers ------------------------------------------------------------------------------ */

static avr_cycle_count_t echo_end(avr_t *avr, avr_cycle_count_t when, void *param)
{
	ranger_t *r = param;
	avr_raise_irq(r->irq, 0);
	return 0;
}

static avr_cycle_count_t echo_start(avr_t *avr, avr_cycle_count_t when, void *param)
{
	ranger_t *r = param;
	if ((avr->data[R_DDRD] >> r->pin) & 1)
		return 0;  /* the AVR still drives the pin: the echo fights it and it reads its own level */
	avr_raise_irq(r->irq, 1);
	int cm = r->cm < 1 ? 1 : r->cm;
	avr_cycle_timer_register_usec(avr, (uint32_t)cm * US_PER_CM, echo_end, r);
	return 0;
}

static void ranger_pin(avr_irq_t *irq, uint32_t value, void *param)
{
	ranger_t *r = param;
	avr_t *avr = r->board->avr;
	if (!((avr->data[R_DDRD] >> r->pin) & 1))
		return;  /* an input: the change is the echo we drive ourselves */
	int level = value & 1;
	if (level == r->level)
		return;
	r->level = level;
	if (level) {
		r->rise = avr->cycle;
		avr_cycle_timer_cancel(avr, echo_start, r);
		avr_cycle_timer_cancel(avr, echo_end, r);
		return;
	}
	r->triggers++;
	if (avr->cycle - r->rise < MIN_TRIGGER_CYCLES) {
		r->short_triggers++;
		return;
	}
	if (r->cm <= NO_ECHO_CM)
		avr_cycle_timer_register_usec(avr, HOLDOFF_US, echo_start, r);
}

/* -- servo: the width of each high pulse on PB2 --------------------------------------------- */

static void servo_pin(avr_irq_t *irq, uint32_t value, void *param)
{
	board_t *b = param;
	int level = value & 1;
	if (level == b->servo_level)
		return;
	b->servo_level = level;
	if (level)
		b->servo_rise = b->avr->cycle;
	else if (b->servo_rise) {
		b->servo_width = b->avr->cycle - b->servo_rise;
		b->servo_last = b->avr->cycle;
	}
}

/* The pulse OC1B makes, from Timer1's registers (ATmega328P datasheet, 16-bit Timer/Counter1): in a
 * PWM mode with COM1B set, the high time and period in CPU cycles; 0 when OC1B is not a PWM.
 * (simavr 1.6's timer waveforms are approximate: see timers.c.) */
static int oc1b_pulse(avr_t *avr, uint64_t *high, uint64_t *period)
{
	static const unsigned prescale[8] = { 0, 1, 8, 64, 256, 1024, 0, 0 };
	uint8_t a = avr->data[R_TCCR1A], bb = avr->data[R_TCCR1B];
	unsigned wgm = (a & 3) | ((bb >> 1) & 0xC), com = (a >> 4) & 3, clk = prescale[bb & 7];
	unsigned ocr = avr->data[R_OCR1BL] | (avr->data[R_OCR1BL + 1] << 8);
	unsigned icr = avr->data[R_ICR1L] | (avr->data[R_ICR1L + 1] << 8);
	unsigned ocra = avr->data[R_OCR1AL] | (avr->data[R_OCR1AL + 1] << 8);
	static const int kind[16] = { 0, 2, 2, 2, 0, 1, 1, 1, 2, 2, 2, 2, 0, 0, 1, 1 };  /* 1 fast, 2 dual-slope */
	static const unsigned fixed_top[16] = { 0, 0xFF, 0x1FF, 0x3FF, 0, 0xFF, 0x1FF, 0x3FF };
	if (com < 2 || !clk || !kind[wgm] || !((avr->data[R_DDRB] >> 2) & 1))
		return 0;
	unsigned top = fixed_top[wgm] ? fixed_top[wgm] : (wgm == 9 || wgm == 11 || wgm == 15) ? ocra : icr;
	uint64_t ticks, span;
	if (kind[wgm] == 1) {
		span = top + 1;
		ticks = ocr >= top ? span : ocr + 1;
	} else {
		span = 2 * (uint64_t)top;
		ticks = ocr >= top ? span : 2 * (uint64_t)ocr;
	}
	if (com == 3)
		ticks = span - ticks;
	*high = ticks * clk;
	*period = span * clk;
	return 1;
}

/* -- UART0 ---------------------------------------------------------------------------------- */

static void uart_push(board_t *b)
{
	while (b->rxq_len && !b->uart_xoff) {
		uint8_t byte = b->rxq[b->rxq_head];
		b->rxq_head = (b->rxq_head + 1) % UART_QUEUE;
		b->rxq_len--;
		avr_raise_irq(b->uart_in, byte);
	}
}

static void uart_xon(avr_irq_t *irq, uint32_t value, void *param)
{
	board_t *b = param;
	b->uart_xoff = 0;
	uart_push(b);
}

static void uart_xoff(avr_irq_t *irq, uint32_t value, void *param)
{
	((board_t *)param)->uart_xoff = 1;
}

static void uart_out(avr_irq_t *irq, uint32_t value, void *param)
{
	board_t *b = param;
	uint8_t byte = value & 0xFF;
	if (b->pty_fd >= 0) {
		if (write(b->pty_fd, &byte, 1) != 1 && errno != EAGAIN && errno != EIO)
			b->tx_dropped++;
		return;
	}
	if (b->tx_len < TX_MAX)
		b->tx[b->tx_len++] = byte;
	else
		b->tx_dropped++;
}

void board_uart_feed(board_t *b, const uint8_t *data, unsigned len)
{
	for (unsigned i = 0; i < len && b->rxq_len < UART_QUEUE; i++) {
		b->rxq[(b->rxq_head + b->rxq_len) % UART_QUEUE] = data[i];
		b->rxq_len++;
	}
	uart_push(b);
}

/* -- button and battery ------------------------------------------------------------------- */

void board_set_button(board_t *b, int present)
{
	b->button = present != 0;
	/* the button closes PC0 to ground; open, the pin floats to the AVR's own pull-up, which an
	 * external "pull" of 1 stands for here */
	avr_ioport_external_t ext = { .name = 'C', .mask = 1, .value = b->button ? 0 : 1 };
	avr_ioctl(b->avr, AVR_IOCTL_IOPORT_SET_EXTERNAL('C'), &ext);
	avr_raise_irq(avr_io_getirq(b->avr, AVR_IOCTL_IOPORT_GETIRQ('C'), 0), ext.value);
}

void board_set_battery(board_t *b, int millivolts)
{
	b->battery_mv = millivolts;
	avr_raise_irq(avr_io_getirq(b->avr, AVR_IOCTL_ADC_GETIRQ, ADC_IRQ_ADC1), (uint32_t)millivolts);
}

/* -- wiring it all -------------------------------------------------------------------------- */

void board_init(board_t *b, avr_t *avr)
{
	memset(b, 0, sizeof(*b));
	b->avr = avr;
	b->pty_fd = -1;
	b->imu_present = 1;
	for (int i = 0; i < 4; i++) {
		ranger_t *r = &b->rangers[i];
		r->pin = 4 + i;
		r->cm = NO_ECHO_CM + 1;
		r->board = b;
		r->irq = avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('D'), r->pin);
		avr_irq_register_notify(r->irq, ranger_pin, r);
	}
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_IOPORT_GETIRQ('B'), 2), servo_pin, b);

	uint32_t flags = 0;
	avr_ioctl(avr, AVR_IOCTL_UART_GET_FLAGS('0'), &flags);
	flags &= ~(AVR_UART_FLAG_STDIO | AVR_UART_FLAG_POLL_SLEEP);  /* no console, no usleep */
	avr_ioctl(avr, AVR_IOCTL_UART_SET_FLAGS('0'), &flags);
	b->uart_in = avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_INPUT);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUTPUT), uart_out, b);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XON), uart_xon, b);
	avr_irq_register_notify(avr_io_getirq(avr, AVR_IOCTL_UART_GETIRQ('0'), UART_IRQ_OUT_XOFF), uart_xoff, b);

	board_set_button(b, 0);
	board_set_battery(b, 0);
	i2c_init(b);
}

static int pwm_duty(avr_t *avr, int com_bit, int ocr, int port, int ddr, int bit)
{
	if ((avr->data[R_TCCR2A] >> com_bit) & 1)  /* COM2x1: the pin follows the compare unit */
		return (avr->data[ddr] >> bit) & 1 ? avr->data[ocr] : 0;
	return port_bit(avr, port, ddr, bit) ? 255 : 0;
}

static void hex(char *out, const uint8_t *data, unsigned len)
{
	for (unsigned i = 0; i < len; i++)
		sprintf(out + 2 * i, "%02x", data[i]);
	out[2 * len] = 0;
}

/* One line: every actuator, and what the AVR sent since the last report (which it then forgets). */
void board_report(board_t *b, char *out, unsigned size)
{
	avr_t *avr = b->avr;
	static char tx[2 * TX_MAX + 1];
	char l1[33], l2[33];
	uint8_t line1[16], line2[16];
	lcd_lines(&b->lcd, line1, line2);
	hex(l1, line1, 16);
	hex(l2, line2, 16);
	hex(tx, b->tx, b->tx_len);
	b->tx_len = 0;
	const char *cpu = avr->state == cpu_Sleeping ? "sleeping"
		: avr->state == cpu_Done ? "done" : avr->state == cpu_Crashed ? "crashed" : "running";
	uint64_t high = 0, period = 0;
	if (!oc1b_pulse(avr, &high, &period) && b->servo_last && avr->cycle - b->servo_last < 3 * F_CPU_HZ / 50) {
		high = b->servo_width;  /* a pulse made by hand on the pin: measured */
		period = 0;
	}
	snprintf(out, size,
		"cycle=%llu cpu=%s tx=%s "
		"lpwm=%d ldir=%d lbrake=%d rpwm=%d rdir=%d rbrake=%d "
		"servo_us=%.1f servo_period_us=%.1f lcd1=%s lcd2=%s backlight=%d "
		"lcd_busy=%u twi_nacks=%u triggers=%u,%u,%u,%u short_triggers=%u tx_dropped=%u",
		(unsigned long long)avr->cycle, cpu, tx,
		pwm_duty(avr, 5, R_OCR2B, R_PORTD, R_DDRD, 3), port_bit(avr, R_PORTB, R_DDRB, 4),
		port_bit(avr, R_PORTB, R_DDRB, 1),
		pwm_duty(avr, 7, R_OCR2A, R_PORTB, R_DDRB, 3), port_bit(avr, R_PORTB, R_DDRB, 5),
		port_bit(avr, R_PORTB, R_DDRB, 0),
		high / (double)(F_CPU_HZ / 1000000), period / (double)(F_CPU_HZ / 1000000),
		l1, l2, (b->pcf_port >> 3) & 1,
		b->lcd.busy_violations, b->twi_nacks,
		b->rangers[0].triggers, b->rangers[1].triggers, b->rangers[2].triggers, b->rangers[3].triggers,
		b->rangers[0].short_triggers + b->rangers[1].short_triggers + b->rangers[2].short_triggers
			+ b->rangers[3].short_triggers,
		b->tx_dropped);
}
