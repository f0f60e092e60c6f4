/* rdsim: R.D's base firmware (an AVR ELF) on a simulated ATmega328P at 16 MHz, on a simulated Uno.
 *
 *   rdsim [--pty] [--realtime] [--no-imu] FIRMWARE.elf
 *
 * The control channel is stdin/stdout, one line each way (see docs/hardware.md):
 *   range L R F B | gyro RAW | button 0|1 | battery MV | uart HEX   -> "ok"
 *   run CYCLES -> "ok <report>" after CYCLES of simulated time;  state -> "ok <report>";  quit
 * Bad commands answer "err <why>" and change nothing. --pty bridges UART0 to a pseudo-terminal
 * (its path is in the "ready" line) instead of the "uart" command and the report's "tx=";
 * --realtime runs the AVR paced to the wall clock by itself ("run" is refused), until killed
 * (its stdin may be closed: the sensors then keep their values), so that
 *   rdsim --pty --realtime base.elf   and   rdbot brain --serial /dev/pts/N
 * are the brain and the flashed program, as over a real Uno's USB.
 * A missing or non-AVR FIRMWARE is refused with one line and exit status 2. */
#define _XOPEN_SOURCE 700
#define _DEFAULT_SOURCE
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>
#include <simavr/sim_avr.h>
#include <simavr/sim_elf.h>
#include <simavr/sim_cycle_timers.h>
#include <simavr/avr_extint.h>
#include "board.h"

#define EM_AVR 83
#define SLICE_CYCLES (F_CPU_HZ / 1000)  /* a pty or the wall clock is looked at every 1 ms simulated */
#define REPORT_MAX (2 * TX_MAX + 1024)

static board_t board;
static avr_t *avr;
static avr_cycle_count_t deadline;  /* where simulated time has been asked to go */
static int proto_out = -1;          /* the control channel's output (stdout, kept for it alone) */
static int realtime;

static void logger(avr_t *a, const int level, const char *format, va_list ap)
{
	if (level <= LOG_ERROR)  /* simavr's own chatter stays off the control channel */
		vfprintf(stderr, format, ap);
}

static void idle(avr_t *a, avr_cycle_count_t how_long)
{
	/* simavr's default sleeps the wall clock through the AVR's sleep; here idle cycles are free */
}

static void reply(const char *fmt, ...)
{
	static char line[REPORT_MAX + 64];
	va_list ap;
	va_start(ap, fmt);
	int n = vsnprintf(line, sizeof(line) - 1, fmt, ap);
	va_end(ap);
	if (n > (int)sizeof(line) - 2)
		n = sizeof(line) - 2;
	line[n++] = '\n';
	for (int off = 0; off < n;) {
		ssize_t w = write(proto_out, line + off, n - off);
		if (w <= 0)
			exit(0);  /* the controlling process is gone */
		off += w;
	}
}

static int refuse(const char *path)
{
	unsigned char h[20];
	FILE *f = fopen(path, "rb");
	if (!f) {
		fprintf(stderr, "rdsim: %s: %s; build the firmware first (make -C firmware/base)\n", path, strerror(errno));
		return 1;
	}
	size_t n = fread(h, 1, sizeof(h), f);
	fclose(f);
	if (n < sizeof(h) || memcmp(h, "\177ELF", 4)) {
		fprintf(stderr, "rdsim: %s is not an ELF file; give the firmware's .elf (not its .hex)\n", path);
		return 1;
	}
	int machine = h[5] == 2 ? (h[18] << 8) | h[19] : h[18] | (h[19] << 8);
	if (machine != EM_AVR) {
		fprintf(stderr, "rdsim: %s is an ELF for machine %d, not AVR (83); build it with avr-gcc\n", path, machine);
		return 1;
	}
	return 0;
}

static avr_cycle_count_t wake(avr_t *a, avr_cycle_count_t when, void *param)
{
	return 0;  /* a timer at the deadline, so a sleeping AVR does not skip past it */
}

static void pty_poll(void)
{
	uint8_t buf[256];
	ssize_t n;
	while (board.pty_fd >= 0 && (n = read(board.pty_fd, buf, sizeof(buf))) > 0)
		board_uart_feed(&board, buf, (unsigned)n);
}

/* Advance simulated time to `deadline`, a 1 ms slice at a time. */
static void advance(void)
{
	while (avr->cycle < deadline) {
		avr_cycle_count_t end = avr->cycle + SLICE_CYCLES < deadline ? avr->cycle + SLICE_CYCLES : deadline;
		pty_poll();
		avr_cycle_timer_register(avr, end - avr->cycle, wake, NULL);
		while (avr->cycle < end) {
			int state = avr_run(avr);
			if (state == cpu_Done || state == cpu_Crashed) {
				avr->cycle = deadline;  /* a dead MCU: time passes, nothing answers */
				return;
			}
		}
	}
}

static int parse_int(const char *s, long low, long high, long *out)
{
	char *end;
	errno = 0;
	long v = strtol(s, &end, 0);
	if (errno || end == s || *end || v < low || v > high)
		return 0;
	*out = v;
	return 1;
}

static void command(char *line)
{
	static char report[REPORT_MAX];
	char *argv[8];
	int argc = 0;
	for (char *tok = strtok(line, " \t\r"); tok && argc < 8; tok = strtok(NULL, " \t\r"))
		argv[argc++] = tok;
	if (!argc)
		return;
	long v[4];
	const char *cmd = argv[0];
	if (!strcmp(cmd, "range")) {
		if (argc != 5) {
			reply("err range takes 4 distances in cm (left right front back)");
			return;
		}
		for (int i = 0; i < 4; i++)
			if (!parse_int(argv[i + 1], 0, 255, &v[i])) {
				reply("err range: %s is not a distance 0..255 cm", argv[i + 1]);
				return;
			}
		for (int i = 0; i < 4; i++)
			board.rangers[i].cm = (int)v[i];
	} else if (!strcmp(cmd, "gyro")) {
		if (argc != 2 || !parse_int(argv[1], -32768, 32767, v)) {
			reply("err gyro takes one raw int16 (131 LSB per deg/s)");
			return;
		}
		board.gyro_z = (int16_t)v[0];
	} else if (!strcmp(cmd, "button")) {
		if (argc != 2 || !parse_int(argv[1], 0, 1, v)) {
			reply("err button takes 1 (tray present) or 0");
			return;
		}
		board_set_button(&board, (int)v[0]);
	} else if (!strcmp(cmd, "battery")) {
		if (argc != 2 || !parse_int(argv[1], 0, 5000, v)) {
			reply("err battery takes the pin's voltage in mV, 0..5000");
			return;
		}
		board_set_battery(&board, (int)v[0]);
	} else if (!strcmp(cmd, "imu")) {
		if (argc != 2 || !parse_int(argv[1], 0, 1, v)) {
			reply("err imu takes 1 (wired) or 0 (missing)");
			return;
		}
		board.imu_present = (int)v[0];
	} else if (!strcmp(cmd, "uart")) {
		size_t n = argc == 2 ? strlen(argv[1]) : 1;
		uint8_t bytes[512];
		if (argc != 2 || n % 2 || n / 2 > sizeof(bytes) || board.pty_fd >= 0) {
			reply(board.pty_fd >= 0 ? "err uart: UART0 is on the pty" : "err uart takes up to 512 bytes in hex");
			return;
		}
		for (size_t i = 0; i < n / 2; i++) {
			unsigned x;
			if (sscanf(argv[1] + 2 * i, "%2x", &x) != 1) {
				reply("err uart: %s is not hex", argv[1]);
				return;
			}
			bytes[i] = (uint8_t)x;
		}
		board_uart_feed(&board, bytes, (unsigned)(n / 2));
	} else if (!strcmp(cmd, "run")) {
		if (realtime || argc != 2 || !parse_int(argv[1], 0, 16000L * 1000 * 60, v)) {
			reply(realtime ? "err run: the AVR runs on the wall clock (--realtime)"
			               : "err run takes a cycle count 0..960000000 (60 s)");
			return;
		}
		deadline += (avr_cycle_count_t)v[0];
		advance();
		board_report(&board, report, sizeof(report));
		reply("ok %s", report);
		return;
	} else if (!strcmp(cmd, "state")) {
		board_report(&board, report, sizeof(report));
		reply("ok %s", report);
		return;
	} else if (!strcmp(cmd, "quit")) {
		exit(0);
	} else {
		reply("err unknown command %s (range, gyro, button, battery, imu, uart, run, state, quit)", cmd);
		return;
	}
	reply("ok");
}

/* Read what stdin has; run each complete line. Returns 0 at end of input. */
static int read_commands(void)
{
	static char buf[4096];
	static size_t len;
	ssize_t n = read(0, buf + len, sizeof(buf) - 1 - len);
	if (n <= 0)
		return n < 0 && errno == EAGAIN;
	len += (size_t)n;
	char *start = buf, *nl;
	while ((nl = memchr(start, '\n', buf + len - start))) {
		*nl = 0;
		command(start);
		start = nl + 1;
	}
	len -= (size_t)(start - buf);
	memmove(buf, start, len);
	if (len == sizeof(buf) - 1)
		len = 0;  /* a line too long to be a command */
	return 1;
}

static int open_pty(char *path, size_t size)
{
	int m = posix_openpt(O_RDWR | O_NOCTTY);
	if (m < 0 || grantpt(m) || unlockpt(m))
		return -1;
	snprintf(path, size, "%s", ptsname(m));
	int s = open(path, O_RDWR | O_NOCTTY);  /* held open: no EIO while the brain is away */
	struct termios t;
	if (s < 0 || tcgetattr(s, &t))
		return -1;
	cfmakeraw(&t);
	tcsetattr(s, TCSANOW, &t);
	fcntl(m, F_SETFL, O_NONBLOCK);
	return m;
}

static double wall_s(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void run_realtime(void)
{
	double start = wall_s();
	int control = 1;  /* stdin still open: without it the AVR runs on, unchanged, until killed */
	fcntl(0, F_SETFL, O_NONBLOCK);
	for (;;) {
		struct pollfd fds[2] = { { .fd = control ? 0 : -1, .events = POLLIN },
		                         { .fd = board.pty_fd, .events = POLLIN } };
		double ahead = (double)deadline / F_CPU_HZ - (wall_s() - start);
		poll(fds, 2, ahead > 0 ? (int)(ahead * 1000) : 0);
		if ((fds[0].revents & (POLLIN | POLLHUP)) && !read_commands())
			control = 0;
		avr_cycle_count_t due = (avr_cycle_count_t)((wall_s() - start) * F_CPU_HZ);
		if (due > deadline + SLICE_CYCLES) {
			deadline = due;
			advance();
		}
	}
}

int main(int argc, char **argv)
{
	int use_pty = 0, imu = 1;
	const char *path = NULL;
	for (int i = 1; i < argc; i++) {
		if (!strcmp(argv[i], "--pty"))
			use_pty = 1;
		else if (!strcmp(argv[i], "--realtime"))
			realtime = 1;
		else if (!strcmp(argv[i], "--no-imu"))
			imu = 0;
		else if (argv[i][0] == '-' || path) {
			fprintf(stderr, "rdsim: usage: rdsim [--pty] [--realtime] [--no-imu] FIRMWARE.elf\n");
			return 2;
		} else
			path = argv[i];
	}
	if (!path) {
		fprintf(stderr, "rdsim: usage: rdsim [--pty] [--realtime] [--no-imu] FIRMWARE.elf\n");
		return 2;
	}
	if (refuse(path))
		return 2;
	proto_out = dup(1);
	dup2(2, 1);  /* stray prints from the library go to stderr, never into the control channel */
	avr_global_logger_set(logger);

	elf_firmware_t fw;
	memset(&fw, 0, sizeof(fw));
	if (elf_read_firmware(path, &fw)) {
		fprintf(stderr, "rdsim: %s: simavr cannot load this ELF; rebuild it with avr-gcc\n", path);
		return 2;
	}
	avr = avr_make_mcu_by_name("atmega328p");
	if (!avr || avr_init(avr)) {
		fprintf(stderr, "rdsim: this simavr has no ATmega328P\n");
		return 2;
	}
	avr_load_firmware(avr, &fw);
	avr->frequency = F_CPU_HZ;
	avr->vcc = avr->avcc = 5000;  /* the Uno's 5 V rail is the ADC's AVcc reference */
	avr->aref = 5000;
	avr->sleep = idle;
	/* simavr polls INT0/INT1 (PD2, PD3) every cycle while the pin is low in the low-level mode,
	 * ISC = 0, the reset default, enabled in EIMSK or not: PD3 is the left motor's PWM, so a
	 * stopped motor would cost a callback a cycle. A low-level INT0/INT1 is then an edge. */
	avr_extint_set_strict_lvl_trig(avr, 0, 0);
	avr_extint_set_strict_lvl_trig(avr, 1, 0);
	timers_fix(avr);
	avr->log = LOG_WARNING;
	board_init(&board, avr);
	board.imu_present = imu;

	char pty[128] = "";
	if (use_pty && (board.pty_fd = open_pty(pty, sizeof(pty))) < 0) {
		fprintf(stderr, "rdsim: cannot create a pseudo-terminal: %s\n", strerror(errno));
		return 2;
	}
	if (use_pty)
		fprintf(stderr, "rdsim: UART0 on %s\n", pty);
	reply("ready mcu=atmega328p f_cpu=%u%s%s", F_CPU_HZ, use_pty ? " pty=" : "", pty);
	if (realtime) {
		run_realtime();
		return 0;
	}
	while (read_commands())
		;
	return 0;
}
