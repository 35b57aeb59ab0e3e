"""Bad command-line values end in an argparse error naming the value, exit code 2."""

from __future__ import annotations

import argparse

import pytest

from slipctl.argtypes import integer, number
from slipctl.cli import main


@pytest.mark.parametrize(
    ("argv", "fragment"),
    [
        (["sim", "--height", "-1"], "'-1' must be >= 0.0"),
        (["sim", "--mu", "nan"], "'nan' must be finite"),
        (["sim", "--duration", "0"], "'0' must be > 0.0"),
        (["sim", "--angle", "95"], "'95' must be < 90.0"),
        (["sim", "--kp", "fast"], "'fast' is not a number"),
        (["sweep", "--jobs", "0"], "'0' must be in 1.."),
        (["hil", "--seconds", "-3"], "'-3' must be > 0.0"),
        (["run", "--port", "x", "--rt-priority", "120"], "'120' must be in 1..99"),
    ],
)
def test_bad_values_are_named(argv, fragment, capsys):
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert fragment in capsys.readouterr().err


def test_unwritable_output_is_a_message_not_a_traceback(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    code = main(["compare", "--out", str(blocker / "sub"), "--controllers", "standard", "--quiet"])
    assert code == 2
    assert "slipctl compare:" in capsys.readouterr().err


def test_number_bounds_by_hand():
    p = number(0.0, 1.0, lo_open=True)
    assert p("1") == 1.0
    for bad in ("0", "-0.1", "1.5", "inf"):
        with pytest.raises(argparse.ArgumentTypeError):
            p(bad)
    assert integer(1, 3)("3") == 3
    with pytest.raises(argparse.ArgumentTypeError):
        integer(1, 3)("4")
