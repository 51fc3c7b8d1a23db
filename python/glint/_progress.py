"""The progress bar of ``glint.ray``: one line on stderr over all frames of a run (done, failed,
elapsed and left), redrawn as frames finish."""

from __future__ import annotations

import sys
import time


class Progress:
    def __init__(self, total: int, quiet: bool = False, stream=sys.stderr) -> None:
        self.total, self.done, self.failed = total, 0, 0
        self.quiet, self.stream, self.start = quiet, stream, time.monotonic()
        self._tty = hasattr(stream, "isatty") and stream.isatty()
        self._last = -1.0

    def frame_done(self, ok: bool) -> None:
        self.done += 1
        self.failed += 0 if ok else 1
        self.draw()

    def draw(self, final: bool = False) -> None:
        if self.quiet:
            return
        now = time.monotonic()
        # Without a terminal, a line every few seconds instead of redrawing one.
        if not self._tty and not final and now - self._last < 5.0:
            return
        self._last = now
        elapsed = now - self.start
        share = self.done / self.total if self.total else 1.0
        left = elapsed / share - elapsed if share > 0 else float("nan")
        bar = "#" * int(30 * share) + "." * (30 - int(30 * share))
        line = f"[{bar}] {self.done}/{self.total} frames, {self.failed} failed, {elapsed:.1f} s"
        if 0 < share < 1:
            line += f", about {left:.0f} s left"
        end = "\n" if final or not self._tty else ""
        self.stream.write(("\r" if self._tty else "") + line + end)
        self.stream.flush()
