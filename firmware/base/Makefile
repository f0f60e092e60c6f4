# R.D's base firmware. `make` builds build/base.hex and build/base.elf for the Uno with Debian's
# arduino-mk and checks the budgets; `make flash PORT=/dev/ttyACM0` uploads with avrdude;
# `make host` builds the same core as a shared library for the tests (rdbot.base.firmware);
# `make bench` builds build/bench.elf, the core timed by Timer1 (bench/firmware.py runs it in simavr).

FLASH_BUDGET := 24576
RAM_BUDGET := 1200
PORT ?= /dev/ttyACM0

CORE_SRCS := $(wildcard core/*.cpp)
CORE_HDRS := $(wildcard core/*.h)

ARDUINO_DIR ?= /usr/share/arduino
BOARD_TAG = uno
ARDUINO_LIBS = Wire
TARGET = base
ARDUINO_QUIET = 1
OBJDIR = build
LOCAL_CPP_SRCS = $(wildcard *.cpp) $(CORE_SRCS)
CPPFLAGS += -DDECIMAL_DIG=17
# Debian's core 1.8.7 with gcc-avr 5.4 needs DECIMAL_DIG (see the docs' RECIPES)
include $(ARDUINO_DIR)/Arduino.mk

.DEFAULT_GOAL := budget

# flash = .text + .data, static RAM = .data + .bss (avr-size's Berkeley columns)
budget: $(TARGET_HEX)
	@avr-size $(TARGET_ELF) | awk -v flash=$(FLASH_BUDGET) -v ram=$(RAM_BUDGET) 'NR == 2 { \
	  f = $$1 + $$2; r = $$2 + $$3; \
	  printf "base.elf: flash %d of %d B budget (32768 on the Uno), static RAM %d of %d B budget (2048)\n", f, flash, r, ram; \
	  if (f > flash || r > ram) { print "over budget: make the firmware smaller"; exit 1 } }'

flash: budget
	avrdude -p atmega328p -c arduino -P $(PORT) -b 115200 -D -U flash:w:$(TARGET_HEX):i

HOST_LIB := build/host/librdbase.so
host: $(HOST_LIB)
$(HOST_LIB): $(CORE_SRCS) $(CORE_HDRS) host/host_api.cpp
	@mkdir -p $(dir $@)
	g++ -std=c++17 -O2 -Wall -Wextra -Werror -fPIC -shared $(CORE_SRCS) host/host_api.cpp -o $@

BENCH_ELF := build/bench.elf
bench: $(BENCH_ELF)
$(BENCH_ELF): $(CORE_SRCS) $(CORE_HDRS) bench/bench_main.cpp
	@mkdir -p $(dir $@)
	avr-g++ -mmcu=atmega328p -DF_CPU=16000000UL -Os -std=gnu++11 -Wall -Wextra $(CORE_SRCS) bench/bench_main.cpp -o $@

.PHONY: budget flash host bench
