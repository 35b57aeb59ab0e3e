"""``slipctl config``: the defaults round-trip through TOML, bad files name the key."""

from __future__ import annotations

import subprocess
import sys

import slipctl
from slipctl.cli import main


def test_default_toml_round_trips(tmp_path, capsys):
    assert main(["config"]) == 0
    path = tmp_path / "vehicle.toml"
    path.write_text(capsys.readouterr().out)
    assert slipctl.ControllerConfig.from_toml(path) == slipctl.ControllerConfig()


def test_edited_file_is_applied(tmp_path, capsys):
    path = tmp_path / "vehicle.toml"
    path.write_text('kp = 2.5\nslip_mode = "standard"\n')
    assert main(["config", "--toml", str(path)]) == 0
    out = capsys.readouterr().out
    assert "kp = 2.5\n" in out and 'slip_mode = "standard"\n' in out


def test_bad_file_exits_2_naming_the_key(tmp_path):
    path = tmp_path / "vehicle.toml"
    path.write_text("kd = -1.0\n")
    proc = subprocess.run(
        [sys.executable, "-m", "slipctl.cli", "config", "--toml", str(path)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert "`kd`" in proc.stderr
