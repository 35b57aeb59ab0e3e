"""Every command the host sent, kept without creating garbage-collected objects.

A list of (seq, bytes) tuples grows into tens of thousands of tracked objects, and a full
garbage collection over them stalls the 1 ms loop for milliseconds; flat arrays do not.
"""

from __future__ import annotations

from array import array
from collections.abc import Iterator


class SentLog:
    def __init__(self) -> None:
        self._seq = array("H")
        self._end = array("Q")
        self._wire = bytearray()

    def append(self, seq: int, wire: bytes) -> None:
        self._seq.append(seq)
        self._wire += wire
        self._end.append(len(self._wire))

    def __len__(self) -> int:
        return len(self._seq)

    def __getitem__(self, i: int) -> tuple[int, bytes]:
        start = self._end[i - 1] if i > 0 else 0
        return self._seq[i], bytes(self._wire[start : self._end[i]])

    def __iter__(self) -> Iterator[tuple[int, bytes]]:
        for i in range(len(self._seq)):
            yield self[i]
