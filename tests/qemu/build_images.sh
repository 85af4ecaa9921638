#!/usr/bin/env bash
# ctest fixture `stm32f405_images` (label qemu): brings every Cortex-M4 image the qemu tests boot
# up to date in the stm32f405 tree, once, before them. Each test still builds its own image (then
# a no-op), so it also runs alone; without the fixture two qemu tests started together by
# `ctest -j2` ran two ninja builds in the one tree.
#   build_images.sh SOURCE_DIR
set -euo pipefail
src="${1:?usage: build_images.sh SOURCE_DIR}"
"$(dirname "$0")/cross_build.sh" "$src" "$src/build/stm32f405" insole_fw_qemu_replay insole_fw_qemu_bench insole_fw_qemu_pipeline \
  insole_fw_qemu_stream insole_fw_heel_qemu insole_fw_qemu_fixed
