/* Timer fixes for simavr 1.6's ATmega328P, so a firmware's timers cost what they should.
 *
 * Its mode tables lack the phase-correct PWM modes Arduino's init() selects (Timer0/2 mode 1,
 * Timer1 mode 1): such a timer runs with TOP = 0 and overflows every prescaler tick, a callback
 * every 64 cycles for ever. And it has Timer1's mode 14 (fast PWM, TOP = ICR1: the servo's 50 Hz)
 * as a mode that reads neither ICR1 nor OCR1B once started: written after the clock select, as
 * the datasheet allows, TOP stays 0 and Timer1 overflows every 8 cycles. Here the missing modes
 * get a TOP of 0xFF/0x1FF/0x3FF (single-slope: the period is half the real one, the duty the
 * same), mode 14 is fast PWM on ICR1, and writing ICR1 re-reads it. The harness takes the PWM
 * duty and the servo's pulse from the registers, never from these waveforms. */
#include <string.h>
#include <simavr/avr_timer.h>
#include <simavr/sim_io.h>
#include "board.h"

#define R_TCCR1B 0x81
#define R_ICR1L 0x86

static avr_timer_t *timer_named(avr_t *avr, char name)
{
	for (avr_io_t *io = avr->io_port; io; io = io->next)
		if (!strcmp(io->kind, "timer") && ((avr_timer_t *)io)->name == name)
			return (avr_timer_t *)io;
	return NULL;
}

/* Re-select Timer1's clock (off, then as it was): simavr then re-reads TOP and the OCRs. */
static void icr1_low_write(avr_t *avr, avr_io_addr_t addr, uint8_t v, void *param)
{
	avr_core_watch_write(avr, addr, v);
	uint8_t tccr1b = avr->data[R_TCCR1B];
	avr_io_addr_t io = AVR_DATA_TO_IO(R_TCCR1B);
	if (!(tccr1b & 7) || !avr->io[io].w.c)
		return;
	avr->io[io].w.c(avr, R_TCCR1B, tccr1b & ~7, avr->io[io].w.param);
	avr->io[io].w.c(avr, R_TCCR1B, tccr1b, avr->io[io].w.param);
}

void timers_fix(avr_t *avr)
{
	static const avr_timer_wgm_t pc8 = AVR_TIMER_WGM_FCPWM8(), pc9 = AVR_TIMER_WGM_FCPWM9(),
		pc10 = AVR_TIMER_WGM_FCPWM10(), icfast = AVR_TIMER_WGM_ICFASTPWM();
	avr_timer_t *t;
	if ((t = timer_named(avr, '0')))
		t->wgm_op[1] = pc8;
	if ((t = timer_named(avr, '2')))
		t->wgm_op[1] = pc8;
	if ((t = timer_named(avr, '1'))) {
		t->wgm_op[1] = pc8;
		t->wgm_op[2] = pc9;
		t->wgm_op[3] = pc10;
		t->wgm_op[14] = icfast;
	}
	avr_register_io_write(avr, R_ICR1L, icr1_low_write, NULL);
}
