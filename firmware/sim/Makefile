# The simavr harness: `make -C firmware/sim` builds build/rdsim (needs libsimavr-dev, libelf-dev).
CC ?= gcc
CFLAGS ?= -O2 -g
CFLAGS += -std=c11 -Wall -Wextra -Wno-unused-parameter
LDLIBS = -lsimavr -lelf

BUILD = build
SRC = rdsim.c board.c i2c.c timers.c

$(BUILD)/rdsim: $(SRC) board.h | $(BUILD)
	$(CC) $(CFLAGS) -o $@ $(SRC) $(LDLIBS)

$(BUILD):
	mkdir -p $@

clean:
	rm -rf $(BUILD)

.PHONY: clean
