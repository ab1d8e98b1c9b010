#!/usr/bin/env python3
"""Takes every CPU this process may use at the same instants, as a host that stops its whole
virtual machine does: one SCHED_FIFO process per CPU spins for HOLD_MS at each multiple of
PERIOD_MS of CLOCK_MONOTONIC, for SECONDS. Needs root (SCHED_FIFO).

usage: machine_stall.py HOLD_MS PERIOD_MS SECONDS [PRIORITY]   (default priority 70)
"""
import os
import sys
import time


def spin_on(cpu, hold, period, seconds, priority):
    os.sched_setaffinity(0, {cpu})
    os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        now = time.monotonic()
        start = (int(now / period) + 1) * period
        time.sleep(max(0.0, start - now - 0.0005))  # wake just before, then spin to the edge
        while time.monotonic() < start:
            pass
        while time.monotonic() < start + hold:
            pass


def main():
    if len(sys.argv) not in (4, 5) or sys.argv[1] in ("-h", "--help"):
        print(__doc__.strip(), file=sys.stderr)
        return 2
    hold, period = float(sys.argv[1]) / 1e3, float(sys.argv[2]) / 1e3
    seconds = float(sys.argv[3])
    priority = int(sys.argv[4]) if len(sys.argv) == 5 else 70
    if not (0 < hold < period):
        print("machine_stall.py: HOLD_MS must be above 0 and below PERIOD_MS", file=sys.stderr)
        return 2
    children = []
    for cpu in sorted(os.sched_getaffinity(0)):
        pid = os.fork()
        if pid == 0:
            try:
                spin_on(cpu, hold, period, seconds, priority)
            except PermissionError:
                print("machine_stall.py: SCHED_FIFO refused (needs root)", file=sys.stderr)
                os._exit(1)
            os._exit(0)
        children.append(pid)
    status = 0
    for pid in children:
        _, code = os.waitpid(pid, 0)
        status = status or os.waitstatus_to_exitcode(code)
    return status


if __name__ == "__main__":
    sys.exit(main())
