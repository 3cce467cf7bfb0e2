#!/usr/bin/env bash
# Runs the monitoring firmware on QEMU's mps2-an386 with UART0 on a TCP port, for a host that
# streams an instrument stream into it and reads its event report back.
#
#   hil-sim/qemu-uart.sh <firmware ELF> <TCP port>        (env QEMU_TIMEOUT, default 60 s)
#
# * QEMU listens on 127.0.0.1:<port> and does not start the firmware until one client has
#   connected (server=on,wait=on). Connect, then send the stream within 2 s (the firmware's
#   no-stream timeout counts from the end of its boot, ~0.5 s after the connection).
# * Bytes sent go to UART0 RX; the firmware's event report comes back on the same connection as
#   0x00 followed by one `Frame::Event` frame (docs/wire-format.md), sent after the stream's
#   `End` frame arrives, or after 1 s without a byte once the stream has started (a lost End).
#   The firmware then exits and QEMU closes the connection.
# * The firmware's defmt log (semihosting) is decoded by defmt-print onto stdout; with
#   `-monitor none` and UART0 on TCP nothing else writes to QEMU's stdout, so the binary defmt
#   stream stays clean. Serial lines other than UART0 are not connected.
# * QEMU_ICOUNT=N (optional) adds `-icount shift=N`: SysTick then advances 2^N ns per
#   instruction, and the firmware's `frame_time max_ticks=T` line means T * 40 / 2^N
#   instructions for the slowest frame (decode + monitor), not cycles.
# * Exit status: QEMU's (0 = report sent or no stream; 1 = firmware failure or panic;
#   124 = timeout), or defmt-print's if decoding fails.
set -euo pipefail
elf="${1:?usage: qemu-uart.sh <firmware ELF> <TCP port>}"
port="${2:?usage: qemu-uart.sh <firmware ELF> <TCP port>}"
timeout "${QEMU_TIMEOUT:-60}" qemu-system-arm -cpu cortex-m4 -machine mps2-an386 -nographic \
  -monitor none -semihosting-config enable=on,target=native \
  ${QEMU_ICOUNT:+-icount "shift=${QEMU_ICOUNT}"} \
  -serial "tcp:127.0.0.1:${port},server=on,wait=on" -kernel "$elf" \
  | defmt-print -e "$elf" stdin
