# Profiler I/O firmware for the Arduino Uno, built with Debian's avr toolchain against the
# Arduino core, without the IDE (docs/on-the-float.md, docs/design.md#facts-found-by-trying):
#   apt-get install gcc-avr avr-libc arduino-core-avr      firmware
#   apt-get install simavr libsimavr-dev                    the hardware-in-the-loop harness
#
#   make -C firmware               build/profiler_io.hex (and .elf)
#   make -C firmware test          the framing and MS5837 code, host-compiled, against
#                                  the golden vectors (test/wire_vectors.txt)
#   make -C firmware hil           build/profiler-hil, the simavr harness (hil/profiler_hil.c)
#   make -C firmware flash PORT=/dev/ttyACM0    avrdude, over the Uno's bootloader
#   make -C firmware size | clean

ARDUINO_DIR ?= /usr/share/arduino
CORE := $(ARDUINO_DIR)/hardware/arduino/avr/cores/arduino
WIRE := $(ARDUINO_DIR)/hardware/arduino/avr/libraries/Wire/src
VARIANT := $(ARDUINO_DIR)/hardware/arduino/avr/variants/standard
BUILD ?= build
PORT ?= /dev/ttyACM0
MCU := atmega328p
F_CPU := 16000000L

AVR_CC := avr-gcc
AVR_CXX := avr-g++
AVR_OBJCOPY := avr-objcopy
AVR_SIZE := avr-size
HOST_CC ?= gcc

AVR_FLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -DARDUINO=10807 -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR \
	-Os -g -ffunction-sections -fdata-sections -flto -fno-fat-lto-objects \
	-I$(CORE) -I$(VARIANT) -I$(WIRE) -Iprofiler_io
# gcc-avr 5.4 lacks DECIMAL_DIG for the core's WString.cpp (docs/design.md#facts-found-by-trying)
AVR_CFLAGS := $(AVR_FLAGS) -std=gnu11 -Wall
AVR_CXXFLAGS := $(AVR_FLAGS) -std=gnu++11 -fno-exceptions -fno-threadsafe-statics \
	-fpermissive -DDECIMAL_DIG=__DECIMAL_DIG__ -Wall
AVR_LDFLAGS := -mmcu=$(MCU) -Os -flto -fuse-linker-plugin -Wl,--gc-sections

SKETCH_C := profiler_io/proto.c profiler_io/ms5837.c
SKETCH_HDR := $(wildcard profiler_io/*.h)
CORE_C := $(wildcard $(CORE)/*.c)
CORE_CXX := $(wildcard $(CORE)/*.cpp)
CORE_S := $(wildcard $(CORE)/*.S)
CORE_OBJ := $(patsubst $(CORE)/%,$(BUILD)/core/%.o,$(CORE_C) $(CORE_CXX) $(CORE_S)) \
	$(BUILD)/wire/Wire.cpp.o $(BUILD)/wire/utility/twi.c.o
SKETCH_OBJ := $(patsubst profiler_io/%.c,$(BUILD)/sketch/%.o,$(SKETCH_C)) $(BUILD)/sketch/profiler_io.ino.o

SIMAVR_CFLAGS := $(shell pkg-config --cflags simavr 2>/dev/null || echo -I/usr/include/simavr)
# libsimavr.a needs libelf; link the runtime library directly so libelf-dev is not needed
SIMAVR_LIBS := -lsimavr -l:libelf.so.1 -lutil -lm

.PHONY: all firmware test hil flash size clean
all: firmware
firmware: $(BUILD)/profiler_io.hex

$(BUILD)/core/%.c.o: $(CORE)/%.c
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) -w -c $< -o $@
$(BUILD)/core/%.cpp.o: $(CORE)/%.cpp
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -w -c $< -o $@
$(BUILD)/core/%.S.o: $(CORE)/%.S
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_FLAGS) -x assembler-with-cpp -c $< -o $@
# the Arduino Wire library (I2C), interrupt-driven, with a timeout
$(BUILD)/wire/%.c.o: $(WIRE)/%.c
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) -w -c $< -o $@
$(BUILD)/wire/%.cpp.o: $(WIRE)/%.cpp
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -w -c $< -o $@
$(BUILD)/core.a: $(CORE_OBJ)
	avr-gcc-ar rcs $@ $^

$(BUILD)/sketch/%.o: profiler_io/%.c $(SKETCH_HDR)
	@mkdir -p $(@D)
	$(AVR_CC) $(AVR_CFLAGS) -Wextra -Werror -c $< -o $@
$(BUILD)/sketch/profiler_io.ino.o: profiler_io/profiler_io.ino $(SKETCH_HDR)
	@mkdir -p $(@D)
	$(AVR_CXX) $(AVR_CXXFLAGS) -Wextra -Werror -x c++ -c $< -o $@

$(BUILD)/profiler_io.elf: $(SKETCH_OBJ) $(BUILD)/core.a
	$(AVR_CC) $(AVR_LDFLAGS) $(SKETCH_OBJ) $(BUILD)/core.a -lm -o $@
	$(AVR_SIZE) $@
$(BUILD)/profiler_io.hex: $(BUILD)/profiler_io.elf
	$(AVR_OBJCOPY) -O ihex -R .eeprom $< $@

size: $(BUILD)/profiler_io.elf
	$(AVR_SIZE) -C --mcu=$(MCU) $<

# The Uno's bootloader (optiboot) at 115200 baud; opening the port resets the board.
flash: $(BUILD)/profiler_io.hex
	avrdude -p $(MCU) -c arduino -P $(PORT) -b 115200 -D -U flash:w:$<:i

HOST_CFLAGS := -std=c99 -O2 -Wall -Wextra -Werror -Iprofiler_io
$(BUILD)/test_proto: test/test_proto.c profiler_io/proto.c profiler_io/ms5837.c $(SKETCH_HDR)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) test/test_proto.c profiler_io/proto.c profiler_io/ms5837.c -o $@
test: $(BUILD)/test_proto
	$(BUILD)/test_proto test/wire_vectors.txt

hil: $(BUILD)/profiler-hil
$(BUILD)/profiler-hil: hil/profiler_hil.c profiler_io/ms5837.c profiler_io/ms5837.h
	@mkdir -p $(@D)
	$(HOST_CC) -std=gnu99 -O2 -Wall -Wextra -Iprofiler_io $(SIMAVR_CFLAGS) hil/profiler_hil.c \
		profiler_io/ms5837.c $(SIMAVR_LIBS) -o $@

clean:
	rm -rf $(BUILD)
