"""Progress of a long computation on stderr: a tqdm bar on a terminal, a heartbeat line elsewhere.

No sub-command may compute for more than a minute without either refusing or showing progress
(docs/limits.md). On a terminal that is a tqdm bar. When stderr is not a terminal (a script, a
CI log, a file), a bar would write control characters, so :class:`Heartbeat` prints one plain
line at most every :data:`HEARTBEAT_S` seconds instead, the first only after that long::

    srhc: batch exact: 1200/10000 runs, 31 s

A computation shorter than :data:`HEARTBEAT_S` therefore leaves stderr untouched.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TYPE_CHECKING, Any, TextIO

if TYPE_CHECKING:
    from tqdm import tqdm

__all__ = [
    "Heartbeat",
    "HEARTBEAT_S",
    "progress_bar",
]

#: seconds between two heartbeat lines (and before the first)
HEARTBEAT_S = 30.0


class Heartbeat:
    """A tqdm-like counter (``update``, ``close``, context manager) that prints
    ``srhc: {desc}: {n}/{total} {unit}, {elapsed} s`` to ``stream`` at most every ``interval``
    seconds, timed by ``clock``."""

    def __init__(
        self,
        total: float | None,
        *,
        desc: str,
        unit: str,
        initial: float = 0,
        interval: float = HEARTBEAT_S,
        stream: TextIO | None = None,
        clock: Callable[[], float] = time.monotonic,
        number: str = "{:g}",
    ) -> None:
        self.total, self.desc, self.unit, self.n = total, desc, unit, initial
        self.interval, self.clock, self.number = float(interval), clock, number
        self.stream = sys.stderr if stream is None else stream
        self.t0 = clock()
        self.next = self.t0 + self.interval

    def update(self, k: float = 1) -> None:
        self.n += k
        now = self.clock()
        if now >= self.next:
            n, total = self.number.format(self.n), self.number.format(self.total)
            print(
                f"srhc: {self.desc}: {n}/{total} {self.unit}, {now - self.t0:.0f} s",
                file=self.stream,
                flush=True,
            )
            self.next = now + self.interval

    def close(self) -> None:
        pass

    def __enter__(self) -> Heartbeat:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def progress_bar(
    total: float | None, *, desc: str, unit: str, enabled: bool, force_bar: bool = False, **kw: Any
) -> tqdm | Heartbeat:
    """The progress display of a computation of ``total`` ``unit``: nothing when not
    ``enabled``; a tqdm bar on a terminal (or with ``force_bar``); a :class:`Heartbeat` otherwise.
    ``kw``: ``initial``, and tqdm's ``bar_format`` (ignored by the heartbeat)."""
    from tqdm import tqdm

    if not enabled:
        return tqdm(total=total, disable=True)
    if force_bar or sys.stderr.isatty():
        return tqdm(total=total, desc=desc, unit=unit, leave=False, **kw)
    number = "{:.1f}" if unit == "sim-s" else "{:g}"
    return Heartbeat(
        total,
        desc=desc,
        unit=unit,
        initial=kw.get("initial", 0),
        interval=HEARTBEAT_S,
        number=number,
    )
