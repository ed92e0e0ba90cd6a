# ATmega328P image with Debian's avr-gcc/avr-libc: ELF + Intel HEX + size report.
# The build fails when the image exceeds its budget (flash 8 KB, static RAM 512 B).
# The CMake build (firmware/cmake/avr-gcc.cmake, cmake/avr_image.cmake) makes the same
# image; this file stays for mitotiani.firmware.build_avr() (BUILD=, EXTRA_DEFINES=) and
# the cycle benchmark's `bench` target. Change flags in both.
#
#   make -C firmware/targets/avr                  -> build/firmware/avr/mitotiani.{elf,hex}
#   make -C firmware/targets/avr BAUD=57600       another HC-05 data-mode baud
#   make -C firmware/targets/avr flash PORT=/dev/ttyUSB0
MCU      ?= atmega328p
F_CPU    ?= 16000000UL
ROOT     := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/../..)
BUILD    ?= $(ROOT)/../build/firmware/avr
FLASH_BUDGET ?= 8192
RAM_BUDGET   ?= 512
CHECK_BUDGET ?= 1
PORT     ?= /dev/ttyUSB0
EXTRA_DEFINES ?=
ifdef BAUD
EXTRA_DEFINES += -DMT_BAUD=$(BAUD)UL
endif

CXX     := avr-g++
OBJCOPY := avr-objcopy
SIZE    := avr-size
# -fno-threadsafe-statics / -fno-exceptions / -fno-rtti: nothing of the C++ runtime is
# wanted; -mrelax and LTO make the image smaller. No -mcall-prologues: its shared
# register save/restore costs ~90 cycles per call of the control tick's wheel step (the
# tick would miss its 2,000-cycle budget) for ~150 B of flash.
# With LTO the code is generated at link time, so the link gets the same options.
OPT      := -Os -flto -mrelax
CXXFLAGS := -mmcu=$(MCU) -DF_CPU=$(F_CPU) -std=gnu++14 $(OPT) -ffunction-sections \
            -fdata-sections -fno-exceptions -fno-rtti -fno-threadsafe-statics \
            -Wall -Wextra -Werror $(EXTRA_DEFINES)
LDFLAGS  := -mmcu=$(MCU) $(OPT) -Wl,--gc-sections $(filter-out -D%,$(EXTRA_DEFINES))

SRCS := $(wildcard $(ROOT)/targets/avr/*.cpp)
ASMS := $(wildcard $(ROOT)/targets/avr/*.S)
OBJS := $(patsubst $(ROOT)/targets/avr/%.cpp,$(BUILD)/%.o,$(SRCS)) \
        $(patsubst $(ROOT)/targets/avr/%.S,$(BUILD)/%_S.o,$(ASMS))
HDRS := $(wildcard $(ROOT)/core/*.h $(ROOT)/hal/*.h $(ROOT)/generated/*.h $(ROOT)/targets/avr/*.h)

.PHONY: all size check flash clean bench
all: $(BUILD)/mitotiani.hex size $(if $(filter 1,$(CHECK_BUDGET)),check)

$(BUILD)/%.o: $(ROOT)/targets/avr/%.cpp $(HDRS) | $(BUILD)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(BUILD)/%_S.o: $(ROOT)/targets/avr/%.S $(HDRS) | $(BUILD)
	$(CXX) -mmcu=$(MCU) -x assembler-with-cpp -c $< -o $@

$(BUILD)/mitotiani.elf: $(OBJS)
	$(CXX) $(LDFLAGS) $(OBJS) -o $@

$(BUILD)/mitotiani.hex: $(BUILD)/mitotiani.elf
	$(OBJCOPY) -O ihex -R .eeprom $< $@

$(BUILD):
	mkdir -p $@

size: $(BUILD)/mitotiani.elf
	@$(SIZE) -A $< > $(BUILD)/size.txt
	@awk '/^\.text|^\.data/ {f += $$2} /^\.data|^\.bss|^\.noinit/ {r += $$2} \
	  END {printf "flash %d / %d B, static RAM %d / %d B\n", f, $(FLASH_BUDGET), r, $(RAM_BUDGET)}' \
	  $(BUILD)/size.txt | tee $(BUILD)/budget.txt

check: size
	@awk '/^\.text|^\.data/ {f += $$2} /^\.data|^\.bss|^\.noinit/ {r += $$2} \
	  END {if (f > $(FLASH_BUDGET) || r > $(RAM_BUDGET)) {print "OVER BUDGET"; exit 1}}' $(BUILD)/size.txt

flash: $(BUILD)/mitotiani.hex
	avrdude -c arduino -p m328p -P $(PORT) -b 115200 -D -U flash:w:$<:i

# Cycle counts of the control tick's pieces (benchmarks/firmware_tick_cycles.py).
bench: $(BUILD)/tick_bench.elf
BENCH_SRCS := $(ROOT)/targets/avr/bench/tick_bench.cpp $(ROOT)/targets/avr/clock.cpp $(ROOT)/targets/avr/clock_isr.S \
              $(ROOT)/targets/avr/encoders.cpp \
              $(ROOT)/targets/avr/encoders_isr.S
$(BUILD)/tick_bench.elf: $(BENCH_SRCS) $(HDRS) | $(BUILD)
	$(CXX) $(CXXFLAGS) $(LDFLAGS) $(BENCH_SRCS) -o $@

clean:
	rm -rf $(BUILD)
