# A plain progress bar on stderr for long traces, shown only when stderr is a terminal.
# No dependency: one carriage-returned line, rewritten at most ten times a second, erased at the end.
from __future__ import annotations

import sys
import time
from typing import Optional, TextIO


class Progress:
    """`with Progress(label, total_bytes) as p: p.update(done_bytes)`; silent off a terminal."""

    def __init__(self, label: str, total: Optional[int], stream: TextIO = None,
                 enabled: Optional[bool] = None) -> None:
        self.stream = stream if stream is not None else sys.stderr
        self.enabled = (self.stream.isatty() if enabled is None else enabled) and bool(total)
        self.label = label
        self.total = total or 0
        self._last = 0.0
        self._shown = False

    def update(self, done: int) -> None:
        """Redraws the bar for `done` of `total` units if 0.1 s passed since the last draw."""
        if not self.enabled:
            return
        now = time.monotonic()
        if now - self._last < 0.1:
            return
        self._last = now
        frac = min(max(done / self.total, 0.0), 1.0)
        width = 30
        filled = int(frac * width)
        self.stream.write(f"\r{self.label} [{'#' * filled}{'.' * (width - filled)}] {frac:4.0%}")
        self.stream.flush()
        self._shown = True

    def close(self) -> None:
        """Erases the bar line."""
        if self._shown:
            self.stream.write("\r" + " " * (len(self.label) + 40) + "\r")
            self.stream.flush()
            self._shown = False

    def __enter__(self) -> "Progress":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
