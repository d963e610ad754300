# arduino-build: builds one Arduino Uno sketch headless, with Debian's Arduino core and
# avr-gcc, using the compiler flags of the core's platform.txt. No IDE, no Java, no network.
#
#   make -f tools/arduino-build/Makefile SKETCH=path/to/x.ino [OUT=dir] [INCLUDE="dir ..."]
#   make -f tools/arduino-build/Makefile SKETCH=... upload PORT=/dev/ttyACM0   (needs avrdude)
#
# Writes $(OUT)/<sketch>.elf and .hex (OUT defaults to ./arduino-build) and prints the
# flash and RAM the sketch uses. The sketch's folder is on the include path (put the
# generated header next to it); INCLUDE adds folders.
#
# Needs (Debian): gcc-avr avr-libc binutils-avr arduino-core-avr. It installs nothing.
#
# Like the IDE, the sketch is compiled as C++ (gnu++11) with Arduino.h included first; unlike
# the IDE, no prototypes are generated for the sketch's functions (declare before use).
#
# Debian 12's arduino-core-avr 1.8.7 was written for avr-gcc 7; with Debian's avr-gcc 5.4,
# <float.h> defines DECIMAL_DIG only for C, and the core's WString.cpp uses it from C++
# ("'DECIMAL_DIG' was not declared in this scope"). CXX_FIX defines it as the compiler's own
# __DECIMAL_DIG__ (9 for the 32-bit float and double of AVR).

SKETCH  ?= $(error set SKETCH=path/to/sketch.ino)
OUT     ?= $(CURDIR)/arduino-build
INCLUDE ?=
ARDUINO ?= /usr/share/arduino/hardware/arduino/avr
MCU     := atmega328p
NAME    := $(basename $(notdir $(SKETCH)))

CORE_DIR    := $(ARDUINO)/cores/arduino
VARIANT_DIR := $(ARDUINO)/variants/standard
ifeq ($(wildcard $(CORE_DIR)/Arduino.h),)
$(error the Arduino core is not at $(CORE_DIR): apt-get install arduino-core-avr, or set ARDUINO=)
endif
ifeq ($(shell command -v avr-gcc),)
$(error avr-gcc is not installed: apt-get install gcc-avr avr-libc binutils-avr)
endif

# From platform.txt (compiler.*.flags) and boards.txt (uno.build.*).
TARGET   := -mmcu=$(MCU) -DF_CPU=16000000L -DARDUINO=10807 -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR
INCLUDES := -I$(CORE_DIR) -I$(VARIANT_DIR) -I$(dir $(abspath $(SKETCH))) $(addprefix -I,$(INCLUDE))
C_FLAGS  := -g -Os -Wall -std=gnu11 -ffunction-sections -fdata-sections -flto -fno-fat-lto-objects
CXX_FIX  := -DDECIMAL_DIG=__DECIMAL_DIG__
CXX_FLAGS := -g -Os -Wall -std=gnu++11 -fpermissive -fno-exceptions -ffunction-sections \
             -fdata-sections -fno-threadsafe-statics -Wno-error=narrowing -flto $(CXX_FIX)
LD_FLAGS := -Os -g -flto -fuse-linker-plugin -Wl,--gc-sections -mmcu=$(MCU)

CORE_SOURCES := $(wildcard $(CORE_DIR)/*.c $(CORE_DIR)/*.cpp $(CORE_DIR)/*.S)
CORE_OBJECTS := $(patsubst $(CORE_DIR)/%,$(OUT)/core/%.o,$(CORE_SOURCES))

all: $(OUT)/$(NAME).hex
	@avr-size --mcu=$(MCU) -C --format=avr $(OUT)/$(NAME).elf

$(OUT)/core/%.c.o: $(CORE_DIR)/%.c
	@mkdir -p $(@D)
	avr-gcc -c $(C_FLAGS) $(TARGET) $(INCLUDES) $< -o $@

$(OUT)/core/%.cpp.o: $(CORE_DIR)/%.cpp
	@mkdir -p $(@D)
	avr-g++ -c $(CXX_FLAGS) $(TARGET) $(INCLUDES) $< -o $@

$(OUT)/core/%.S.o: $(CORE_DIR)/%.S
	@mkdir -p $(@D)
	avr-gcc -c -g -x assembler-with-cpp -flto $(TARGET) $(INCLUDES) $< -o $@

$(OUT)/core.a: $(CORE_OBJECTS)
	@rm -f $@
	avr-gcc-ar rcs $@ $^

$(OUT)/$(NAME).ino.o: $(SKETCH)
	@mkdir -p $(@D)
	avr-g++ -c $(CXX_FLAGS) $(TARGET) $(INCLUDES) -x c++ -include Arduino.h $< -o $@

$(OUT)/$(NAME).elf: $(OUT)/$(NAME).ino.o $(OUT)/core.a
	avr-gcc $(LD_FLAGS) -o $@ $^ -lm

$(OUT)/$(NAME).hex: $(OUT)/$(NAME).elf
	avr-objcopy -O ihex -R .eeprom $< $@

upload: $(OUT)/$(NAME).hex
	avrdude -p $(MCU) -c arduino -P $(PORT) -b 115200 -D -U flash:w:$<:i

clean:
	rm -rf $(OUT)

.PHONY: all upload clean
