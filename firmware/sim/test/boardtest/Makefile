# The harness's own test sketch (Debian's Arduino core; see RECIPES.md for the DECIMAL_DIG fix).
BOARD_TAG = uno
ARDUINO_LIBS = Wire
OBJDIR ?= build
CPPFLAGS += -DDECIMAL_DIG=17
include /usr/share/arduino/Arduino.mk
