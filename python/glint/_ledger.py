"""The ledger of a ``glint.ray`` run: a Ray actor (no CPU of its own) to which every attempt of
every task reports when it starts and on which process, so that the driver can tell which tasks
Ray retried after their worker died (Ray retries them itself, ``max_retries``)."""

from __future__ import annotations

import ray


@ray.remote(num_cpus=0, max_restarts=-1)
class Ledger:
    def __init__(self) -> None:
        self._attempts: dict[str, list[dict]] = {}

    def started(self, key: str, pid: int, host: str, at: float) -> None:
        self._attempts.setdefault(key, []).append({"pid": pid, "host": host, "at": at})

    def attempts(self) -> dict[str, list[dict]]:
        return self._attempts
