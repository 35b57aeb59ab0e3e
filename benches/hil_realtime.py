"""Real-time HIL benchmark: the runner against the simulated boards for 60 s at 1 kHz.

Reports (does not assert) the state-to-command latency distribution against the 1 ms
period, deadline misses as the host sees them (command written later than the period less
both frames' wire time at the nominal baud) and as the boards see them (ticks at which an
armed board had no new command). Run from the repository root:

    .venv/bin/python benches/hil_realtime.py [--seconds 60] [--rt-priority 50] [--json out.json]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import sys

from slipctl.hw.hil import HilOptions, run_hil

# firmware_sim from the source tree when it is not installed
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "firmware_sim"))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0)
    parser.add_argument("--rt-priority", type=int, default=None)
    parser.add_argument("--faults", default="")
    parser.add_argument("--json", help="write the full summary here")
    args = parser.parse_args()
    summary = run_hil(
        HilOptions(
            seconds=args.seconds,
            faults_spec=args.faults,
            print_every_s=None,
            rt_priority=args.rt_priority,
        )
    )
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(summary, fh, indent=1, default=str)
    lat = summary["latency_us"]
    with open("/proc/loadavg") as fh:
        load = fh.read().split()[:3]
    cpu = platform.processor() or platform.machine()
    print(f"machine: {cpu}, {os.cpu_count()} cores, load {load}")
    prio = args.rt_priority or "normal (SCHED_OTHER)"
    print(f"rt priority: {prio}; faults: {args.faults or 'none'}")
    print(f"cycles {summary['cycles']}, control steps {summary['control_steps']}")
    print(
        f"latency µs: p50 {lat['p50']}, p99 {lat['p99']}, max {lat['max']}, mean {lat['mean']} "
        f"(deadline {summary['deadline_us']} µs of the {summary['period_us']} µs period)"
    )
    print(f"host deadline misses: {summary['deadline_misses']}")
    print(f"board ticks without a new command while armed: {summary['board_missed_command_ticks']}")
    print(f"states skipped (overrun: newer one already there): {summary['states_skipped']}")
    corrupt = summary["corrupt_commands_applied"]
    print(f"SAFE entries: {summary['safe_entries']}; corrupt applied: {corrupt}")
    print("histogram:", json.dumps(summary["latency_histogram"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
