#!/usr/bin/env bash
# Compiles and links the trigger sketch for an Arduino Uno (ATmega328P, 16 MHz) with Debian's
# gcc-avr and arduino-core-avr, without the Arduino IDE: a check that it builds, and a .hex to
# flash with avrdude (avrdude -p m328p -c arduino -P /dev/ttyACM0 -b 115200 -U flash:w:FILE).
#   tools/arduino/build_sketch.sh [OUT_DIR]     (default: a temporary folder)
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-$(mktemp -d)}
mkdir -p "$out"
core=/usr/share/arduino/hardware/arduino/avr/cores/arduino
variant=/usr/share/arduino/hardware/arduino/avr/variants/standard
for tool in avr-gcc avr-g++ avr-objcopy avr-size; do
  command -v "$tool" >/dev/null || { echo "build_sketch: $tool missing (apt-get install gcc-avr avr-libc)"; exit 77; }
done
[ -f "$core/Arduino.h" ] || { echo "build_sketch: $core missing (apt-get install arduino-core-avr)"; exit 77; }

flags=(-mmcu=atmega328p -DF_CPU=16000000L -DARDUINO=10807 -DARDUINO_AVR_UNO -DARDUINO_ARCH_AVR
       -Os -ffunction-sections -fdata-sections -I"$core" -I"$variant")
cxx_flags=(-std=gnu++11 -fno-exceptions -fno-threadsafe-statics -fpermissive -w)
objects=()
for src in "$core"/*.c "$core"/*.cpp "$core"/*.S; do
  # Arduino's String class, which the sketch does not use, needs a newer avr-gcc than Debian's.
  [ "$(basename "$src")" = WString.cpp ] && continue
  obj="$out/core_$(basename "$src").o"
  case "$src" in
    *.c) avr-gcc "${flags[@]}" -w -c "$src" -o "$obj" ;;
    *.S) avr-gcc "${flags[@]}" -x assembler-with-cpp -c "$src" -o "$obj" ;;
    *) avr-g++ "${flags[@]}" "${cxx_flags[@]}" -c "$src" -o "$obj" ;;
  esac
  objects+=("$obj")
done
# The sketch itself with warnings as errors.
{ echo '#include <Arduino.h>'; cat "$here/df3d_trigger/df3d_trigger.ino"; } > "$out/df3d_trigger.cpp"
avr-g++ "${flags[@]}" -std=gnu++11 -fno-exceptions -fno-threadsafe-statics -Wall -Wextra -Werror -c "$out/df3d_trigger.cpp" \
  -o "$out/df3d_trigger.o"
avr-gcc -mmcu=atmega328p -Os -Wl,--gc-sections "$out/df3d_trigger.o" "${objects[@]}" -o "$out/df3d_trigger.elf" -lm
avr-objcopy -O ihex -R .eeprom "$out/df3d_trigger.elf" "$out/df3d_trigger.hex"
avr-size "$out/df3d_trigger.elf"
echo "build_sketch: $out/df3d_trigger.hex"
