"""How many frames one ``glint.ray`` task renders: Ray spends some milliseconds on every task
(scheduling, the ledger's call, the result's way back; about 20 ms a task on a 2-core machine),
which frames of a few milliseconds cannot hide. So frames go in batches, sized as the run goes
(guided self-scheduling): the first tasks take one frame each, later ones as many as fill about
``TARGET_S`` seconds at the time per frame of the tasks that ended last (not of all so far: a
worker's first frame also pays for its start, numpy's import among it), but never more than
the frames left over four times the task slots, so that the last tasks are small and end
together."""

from __future__ import annotations

from collections import deque
from typing import Optional

# The length of a task aimed at: Ray's cost per task stays about 2% of it.
TARGET_S = 1.0
# Tasks per slot that the remaining frames are shared out into at least.
SHARES_PER_SLOT = 4


class BatchSizer:
    def __init__(self, slots: int, fixed: Optional[int] = None) -> None:
        """``slots``: the tasks the cluster runs at once; ``fixed``: always that many frames."""
        self.slots, self.fixed = max(1, slots), fixed
        # (frames, seconds) of the last tasks, as many as run at once.
        self.recent: deque = deque(maxlen=self.slots)

    def measured(self, frames: int, seconds: float) -> None:
        """Takes the time that ``frames`` frames took in a task."""
        self.recent.append((frames, seconds))

    def next(self, remaining: int) -> int:
        """The frames of the next task, ``remaining`` frames being left (at least 1 of them)."""
        if remaining <= 0:
            return 0
        if self.fixed:
            return min(self.fixed, remaining)
        if not self.recent:
            return 1
        per_frame = sum(s for _, s in self.recent) / sum(f for f, _ in self.recent)
        by_time = TARGET_S / per_frame if per_frame > 0 else remaining
        n = min(by_time, remaining / (SHARES_PER_SLOT * self.slots))
        return max(1, min(remaining, int(n)))
