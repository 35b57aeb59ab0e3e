"""u16 sequence numbers that wrap."""

from __future__ import annotations

SEQ_MOD = 0x10000


def seq_newer(seq: int, than: int) -> bool:
    """``seq`` is ahead of ``than`` by 1..32767 modulo 2**16."""
    return 0 < (seq - than) % SEQ_MOD < SEQ_MOD // 2


def seq_gap(seq: int, last: int) -> int:
    """How many sequence numbers were skipped between ``last`` and a newer ``seq``."""
    return (seq - last) % SEQ_MOD - 1
