#!/usr/bin/env python3
"""The heel-board image's serial stream, on the emulated board (no IMUs attached).

insole_fw_heel_qemu is insole_fw_heel (firmware/app/src/main_board.cpp) linked for QEMU
netduinoplus2 (stack in SRAM: QEMU 7.2 has no CCM). QEMU's SPI1 has no device on its bus, so every
read returns 0: the MPU9250 driver sees WHO_AM_I 0x00, counts the failure and re-initialises, over
and over, while the 400 Hz frame loop goes on. `insole record --serial PTY --stream both
--check-nak` captures USART1 for SECONDS of wall time. Asserted:
  - the broken command is NAKed, the stream command and the final Off are acknowledged;
  - health (INSOLE_HEALTH in the recording) every 400 frames = 1.000 s of board clock, with no IMU
    alive, and a loop record beside each one;
  - the loop counters: frames advance, WHO_AM_I failures and re-inits grow with them (the driver
    keeps trying), no good IMU burst, no fused sample (fusion empty = frames);
  - the UART drain is bounded: at most 230 bytes per frame, and the budget ran out in the frames
    that carry health (QEMU's USART is always ready, so nothing else would stop a blocking drain);
  - raw frames (all IMUs dead, zero registers) arrive, one per board frame, the frame counter gapless
    apart from the records the board counted as dropped; no link error.

  run_heel_stream.py --insole BIN --lcmtypes DIR [--build-dir DIR] [--work DIR] [--seconds 15]
"""
import argparse
import os
import re
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
from run_serial_stream import SRC, start_qemu  # noqa: E402
from lcm_log import read_events  # noqa: E402


def fail(msg):
    print('run_heel_stream: FAIL: ' + msg, file=sys.stderr)
    sys.exit(1)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--insole', required=True)
    ap.add_argument('--lcmtypes', required=True, help='generated Python LCM types (build/host/lcmtypes/python)')
    ap.add_argument('--build-dir', default=os.path.join(SRC, 'build', 'stm32f405'))
    ap.add_argument('--work', default=None)
    ap.add_argument('--seconds', type=float, default=10.0)
    ap.add_argument('--qemu', default='qemu-system-arm')
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp()
    os.makedirs(work, exist_ok=True)

    subprocess.run(['bash', os.path.join(HERE, 'cross_build.sh'), SRC, a.build_dir, 'insole_fw_heel_qemu'],
                   check=True, stdout=subprocess.DEVNULL)
    elf = os.path.join(a.build_dir, 'bin', 'insole_fw_heel_qemu.elf')

    # sleep=off: while the core waits in WFI for the next frame tick, QEMU jumps its virtual clock
    # to the tick instead of waiting in real time, so the board's 400 Hz runs as fast as the
    # emulation allows (a few hundred frames per wall second on a loaded machine, not tied to it).
    qemu, log, pty, _ = start_qemu(a, elf, work, semihost=False, icount='shift=0,sleep=off')
    cap = os.path.join(work, 'heel.rec')
    t0 = time.time()
    ident = []
    try:
        rec = subprocess.run([a.insole, 'record', '--serial', pty[0], '-o', cap, '--max-wait', '5', '--check-nak',
                              '--stream', 'both', '--duration', str(a.seconds)],
                             capture_output=True, text=True, timeout=120)
        # The config sector's real path (hal/stm32f4 flash.cpp, sector 11) under QEMU, whose flash
        # controller is not modelled: the sector reads as zeros (not erased, no magic) and a write
        # does not land. The board must say both, and keep running.
        for args in (['show-identity'], ['set-identity', '--wearer', '7:Baker', '--foot', 'left'], ['show-identity']):
            ident.append(subprocess.run([a.insole, 'link'] + args + ['--serial', pty[0]], capture_output=True,
                                        text=True, timeout=60))
    finally:
        wall = time.time() - t0
        qemu.kill()  # the heel image never exits
        qemu.wait(timeout=30)
    err = rec.stderr.strip()
    print(err)
    for r in ident:
        print('insole link: exit %d: %s %s' % (r.returncode, r.stdout.strip(), r.stderr.strip()))
    if len(ident) != 3:
        fail('the identity commands did not run')
    if ident[0].returncode != 0 or '(corrupt config sector, defaults)' not in ident[0].stdout or \
            not ident[0].stdout.startswith("wearer 0 ''"):
        fail('the boot identity under QEMU is not "unknown wearer, corrupt config sector"')
    if ident[1].returncode != 1 or "refused field 'flash'" not in ident[1].stderr:
        fail('the sector write under QEMU was not reported as failed')
    if ident[2].returncode != 0 or not ident[2].stdout.startswith("wearer 7 'Baker' foot L, CAN node 1 (set over the "
                                                                   "link, not saved"):
        fail('the identity set over the link is not in force (unsaved) after the failed write')
    if rec.returncode != 0:
        fail('insole record exited %d' % rec.returncode)
    summary = err.splitlines()[-1]
    for needle in ['link errors 0 ', '--duration reached']:
        if needle not in summary:
            fail('expected "%s" in: %s' % (needle, summary))
    if 'NAKed the command with the broken CRC' not in err:
        fail('the board did not NAK the broken command')
    acks = int(re.search(r'ack (\d+)', summary).group(1))
    # (a command cut by the USART's own start-up may add a Malformed NAK before the BadCrc one)
    if int(re.search(r'nak (\d+)', summary).group(1)) < 1:
        fail('no NAK counted')
    if acks < 2:
        fail('%d acks: expected the stream command and the final Off to be acknowledged' % acks)
    m = re.search(r'board loop \((\d+) records\): frames (\d+), overruns (\d+), max frame (\d+) us, fusion empty (\d+), '
                  r'WHO_AM_I failures (\d+), mag id failures (\d+), IMU re-inits (\d+), IMU bursts (\d+), SPI errors '
                  r'(\d+), tx bytes (\d+), tx budget exhausted (\d+), rx errors (\d+)', err)
    if not m:
        fail('no board loop counters in the output of insole record')
    (loops, frames, overruns, _max_us, fusion_empty, whoami, _magid, reinits, bursts, spi_err, tx_bytes, budget,
     rx_err) = map(int, m.groups())
    dropped = int(re.search(r'board dropped (\d+)', summary).group(1))
    gaps = int(re.search(r'sequence gaps (\d+)', summary).group(1))

    ev, _ = read_events(cap, a.lcmtypes)
    health = [msg for _, msg in ev.get('INSOLE_HEALTH', [])]
    raw = [msg for _, msg in ev.get('INSOLE_RAW', [])]
    print('run_heel_stream: %.1f s wall: %d raw frames, %d health + %d loop records stored/seen; board: frames %d, '
          'overruns %d, WHO_AM_I failures %d, re-inits %d, SPI errors %d, tx %d bytes, budget exhausted in %d frames, '
          'link drops %d, sequence gaps %d, rx errors %d; %.0f board frames/s of wall time'
          % (wall, len(raw), len(health), loops, frames, overruns, whoami, reinits, spi_err, tx_bytes, budget, dropped,
             gaps, rx_err, frames / wall))

    # Health every 400 frames of the 400 Hz frame clock: 1.000 s apart on the board clock.
    if len(health) < 2 or loops != len(health):
        fail('%d health records, %d loop records: expected at least 2, one loop record per health record'
             % (len(health), loops))
    dts = [(b.t_us - a_.t_us) * 1e-6 for a_, b in zip(health, health[1:])]
    if any(abs(d - 1.0) > 0.003 for d in dts):
        fail('health records not 1 s of board clock apart: %s' % dts)
    if any(h.imu_alive != 0 for h in health):
        fail('an IMU reported alive with nothing on the SPI bus')
    if frames % 400 != 0 or frames < 400 * len(health):
        fail('last loop record at frame %d with %d health records' % (frames, len(health)))
    # The driver keeps failing and re-initialising, and the frame loop keeps going.
    if whoami < frames // 100 or reinits < frames // 100 or bursts != 0 or fusion_empty != frames:
        fail('IMU counters: WHO_AM_I failures %d, re-inits %d, bursts %d, fusion empty %d at frame %d'
             % (whoami, reinits, bursts, fusion_empty, frames))
    # The drain is bounded per frame: QEMU's USART is always ready, so only the budget stops it; the
    # health seconds (raw 192 + health 38 + loop 63 bytes > 230) must have hit it.
    if budget < 1 or tx_bytes > 230 * frames:
        fail('byte budget: exhausted in %d frames, %d bytes in %d frames' % (budget, tx_bytes, frames))
    if overruns > frames // 10:
        fail('%d overruns in %d frames: the frame loop is blocking' % (overruns, frames))
    # One raw frame per board frame from the ack on, gaps only where the board counted a drop.
    if len(raw) < 400 * (len(health) - 1):
        fail('%d raw frames for %d health records' % (len(raw), len(health)))
    steps = [b.frame - a_.frame for a_, b in zip(raw, raw[1:])]
    lost = sum(s - 1 for s in steps)
    if any(s < 1 for s in steps) or lost > dropped + gaps:
        fail('raw frame counter: %d frames missing, board dropped %d, gaps %d' % (lost, dropped, gaps))
    # The frame clock never slips: 2500 us of board time per frame (an overrun would show as 5000).
    slips = [(b.t_us - a_.t_us, n) for a_, b, n in zip(raw, raw[1:], steps) if abs(b.t_us - a_.t_us - 2500 * n) > 10]
    if slips:
        fail('%d raw frames not 2500 us apart per frame, e.g. %s' % (len(slips), slips[:5]))
    if any(any(v != 0 for imu in r.accel for v in imu) or any(s != 0 for s in r.imu_status) for r in raw):
        fail('a raw frame carries data from an IMU that is not there')
    print('run_heel_stream: PASS')


if __name__ == '__main__':
    main()
