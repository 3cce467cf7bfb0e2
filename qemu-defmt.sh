#!/usr/bin/env bash
# Cargo runner for thumbv7em-none-eabihf (see .cargo/config.toml): runs a firmware ELF on
# QEMU's mps2-an386 (Cortex-M4F) with semihosting and decodes its defmt frames.
# The exit status is QEMU's (0 = EXIT_SUCCESS; 1 = EXIT_FAILURE or a panic; 124 = timeout),
# or defmt-print's if decoding fails. Timeout in seconds: QEMU_TIMEOUT (default 60).
set -euo pipefail
elf="${1:?usage: qemu-defmt.sh <firmware ELF>}"
timeout "${QEMU_TIMEOUT:-60}" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
  -semihosting-config enable=on,target=native -kernel "$elf" \
  | defmt-print -e "$elf" stdin
