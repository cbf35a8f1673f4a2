"""Pairing two time-ordered streams by nearest timestamp, with bounded memory.

An item of stream A is settled once stream B has reached past its stamp plus the tolerance
(or ended): it is then paired with the nearest B item within the tolerance, or dropped. Only
items inside that window are ever held.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Iterator
from typing import Generic, TypeVar

A = TypeVar("A")
B = TypeVar("B")


class NearestPairer(Generic[A, B]):
    """Feed items of streams ``a`` and ``b`` in time order; take pairs as they settle."""

    def __init__(self, tolerance_ns: int) -> None:
        self.tolerance_ns = tolerance_ns
        self._a: deque[tuple[int, A]] = deque()
        self._b: deque[tuple[int, B]] = deque()
        self._latest_b = -(1 << 62)
        self.unpaired_a = 0
        self.unpaired_b = 0

    def push_a(self, stamp: int, item: A) -> Iterator[tuple[int, A, int, B]]:
        """Add an item of stream ``a``; yields the pairs that settle."""
        self._a.append((stamp, item))
        yield from self._settle(final=False)

    def push_b(self, stamp: int, item: B) -> Iterator[tuple[int, A, int, B]]:
        """Add an item of stream ``b``; yields the pairs that settle."""
        self._b.append((stamp, item))
        self._latest_b = max(self._latest_b, stamp)
        yield from self._settle(final=False)

    def finish(self) -> Iterator[tuple[int, A, int, B]]:
        """Both streams ended: settle everything held."""
        yield from self._settle(final=True)
        self.unpaired_b += len(self._b)
        self._b.clear()

    def _settle(self, final: bool) -> Iterator[tuple[int, A, int, B]]:
        while self._a and (final or self._latest_b > self._a[0][0] + self.tolerance_ns):
            stamp, item = self._a.popleft()
            while self._b and self._b[0][0] < stamp - self.tolerance_ns:
                self._b.popleft()
                self.unpaired_b += 1
            if not self._b:
                self.unpaired_a += 1
                continue
            best = min(range(len(self._b)), key=lambda i: abs(self._b[i][0] - stamp))
            if abs(self._b[best][0] - stamp) > self.tolerance_ns:
                self.unpaired_a += 1
                continue
            for _ in range(best):  # older b items can no longer pair with anything later
                self._b.popleft()
                self.unpaired_b += 1
            b_stamp, b_item = self._b.popleft()
            yield stamp, item, b_stamp, b_item

    @property
    def held(self) -> int:
        """Items held now (bounded by the tolerance window)."""
        return len(self._a) + len(self._b)
