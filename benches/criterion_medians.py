"""Print the median of every criterion benchmark of the last `cargo bench` run.

Criterion's console line shows the mean's confidence interval; the project
quotes medians, which criterion writes to
``target/criterion/<group>/<bench>/new/estimates.json``.

Run: ``python3 benches/criterion_medians.py [target/criterion]``.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def medians(root: Path) -> dict[str, float]:
    """Benchmark id → median [ns]."""
    out: dict[str, float] = {}
    for est in sorted(root.glob("**/new/estimates.json")):
        bench = est.parent.parent.relative_to(root).as_posix()
        out[bench] = json.loads(est.read_text())["median"]["point_estimate"]
    return out


def main() -> int:
    root = Path(sys.argv[1] if len(sys.argv) > 1 else "target/criterion")
    found = medians(root)
    if not found:
        print(f"no criterion results under {root}: run `cargo bench` first", file=sys.stderr)
        return 1
    width = max(len(name) for name in found)
    for name, ns in found.items():
        print(f"{name:<{width}}  {ns:10.1f} ns")
    return 0


if __name__ == "__main__":
    sys.exit(main())
