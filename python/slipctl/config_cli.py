"""``slipctl config``: print a controller configuration as TOML.

With no argument it prints the defaults (the paper's vehicle, from the Rust
core's ``ControllerConfig::paper()``), ready to save and edit for
``slipctl run --config``; with ``--toml FILE`` it validates that file and prints
the configuration it gives, or names the key at fault.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import slipctl


def to_toml(cfg: slipctl.ControllerConfig) -> str:
    """Flat ``key = value`` lines, in the documented key order."""
    lines = []
    for key, value in cfg.to_dict().items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, str):
            text = f'"{value}"'
        else:
            text = repr(float(value))
        lines.append(f"{key} = {text}")
    return "\n".join(lines) + "\n"


def run(args: argparse.Namespace) -> int:
    """Print the configuration; exit 2 with the error when the file is invalid."""
    try:
        cfg = (
            slipctl.ControllerConfig.from_toml(args.toml)
            if args.toml
            else slipctl.ControllerConfig()
        )
    except (slipctl.ConfigError, OSError) as exc:
        print(f"slipctl config: {exc}", file=sys.stderr)
        return 2
    source = args.toml or "defaults: the paper's vehicle"
    sys.stdout.write(f"# slipctl controller configuration ({source}); see docs/control-law.md\n")
    sys.stdout.write(to_toml(cfg))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Adds ``slipctl config``."""
    p = sub.add_parser("config", help="print the controller configuration as TOML")
    p.add_argument("--toml", type=Path, help="validate this file and print what it gives")
    p.set_defaults(func=run)
