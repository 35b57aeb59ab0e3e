"""Controller.step through the bindings against a plain numpy step.

Run: ``.venv/bin/python benches/python_step.py`` (``make bench`` runs it too).
Prints the median time per call of each, over ``--repeat`` rounds of
``--number`` calls, and their ratio, all measured in one run. The numpy
implementation is the independent one the tests compare with
(tests/numpy_reference.py).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

import slipctl

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
from numpy_reference import NumpyController  # noqa: E402

DIR = np.array([1.0, 0.0, -1.0, 1.0, 1.0, 0.0, -1.0])


def median_ns(call: object, number: int, repeat: int) -> float:
    """Median over `repeat` rounds of the mean time of `number` calls [ns]."""
    rounds = []
    for _ in range(repeat):
        t0 = time.perf_counter_ns()
        for _ in range(number):
            call()  # type: ignore[operator]
        rounds.append((time.perf_counter_ns() - t0) / number)
    return statistics.median(rounds)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--number", type=int, default=20_000)
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--json", type=Path, help="also write the results here")
    args = parser.parse_args()

    omega = DIR * 3.6
    omega[3] = 4.1
    ctl = slipctl.Controller()
    ref = NumpyController(slipctl.ControllerConfig().to_dict())

    # Both return the torques to send, as a loop driving motors would need.
    def rust_step() -> np.ndarray:
        return ctl.step(omega, 0.25, 0.0, 0.0, 0.05, 0.1, 0.2).tau_out_nm

    def numpy_step() -> np.ndarray:
        return ref.step(omega, 0.25, 0.0, 0.0, 0.05, 0.1, 0.2)[0]

    rust_ns = median_ns(rust_step, args.number, args.repeat)
    numpy_ns = median_ns(numpy_step, max(args.number // 20, 100), args.repeat)
    result = {
        "bindings_step_ns": round(rust_ns, 1),
        "numpy_step_ns": round(numpy_ns, 1),
        "speedup": round(numpy_ns / rust_ns, 1),
    }
    print(f"Controller.step via bindings (reading tau_out_nm): {rust_ns:8.0f} ns/call (median)")
    print(f"plain numpy step:                                  {numpy_ns:8.0f} ns/call (median)")
    print(f"bindings are {numpy_ns / rust_ns:.1f}x faster")
    if args.json:
        args.json.write_text(json.dumps(result, indent=2) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
