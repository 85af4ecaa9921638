#!/usr/bin/env bash
# Brings Cortex-M4 images up to date: configures BUILD when it has no build.ninja (with the
# stm32f405 preset when BUILD is SRC/build/stm32f405, else directly with the toolchain file), then
# builds TARGET... in it. Shared by the qemu test scripts and the stm32f405_images fixture.
#   cross_build.sh SRC BUILD TARGET...
set -euo pipefail
[ $# -ge 3 ] || { echo "usage: cross_build.sh SRC BUILD TARGET..." >&2; exit 2; }
src="$1" build="$2"
shift 2
if [ ! -f "$build/build.ninja" ]; then
  if [ "$build" = "$src/build/stm32f405" ]; then
    (cd "$src" && cmake --preset stm32f405 >/dev/null)
  else
    cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=Release \
      -DCMAKE_TOOLCHAIN_FILE="$src/tools/cmake/arm-none-eabi.cmake" >/dev/null
  fi
fi
cmake --build "$build" --target "$@"
