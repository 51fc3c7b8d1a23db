"""The ledger of a ``glint.ray`` run: every attempt of every task says, when it starts, on which
process and host it runs, so that the driver can tell which tasks Ray retried after their
worker died (Ray retries them itself, ``max_retries``).

An attempt is one small file in a hidden directory of the output directory, which every worker
sees already (it writes its frames there): no actor, so no process of its own to start before
the first task can begin (about half a second on a 2-core machine), and no call to wait for.
Each file is written under a temporary name and renamed, so the driver reads whole records
only; the driver removes the directory at the end.
"""

from __future__ import annotations

import json
import os
import shutil
import tempfile
import time

PREFIX = ".glint-ray-attempts-"


class Ledger:
    """The attempts of one run, in ``directory`` (a pickle of this is just the path)."""

    def __init__(self, output_dir: str) -> None:
        self.directory = tempfile.mkdtemp(prefix=PREFIX, dir=output_dir)

    def started(self, task: int, key: str, pid: int, host: str) -> None:
        """Records that an attempt of task number ``task`` (named ``key``) starts here."""
        record = {"key": key, "pid": pid, "host": host, "at": time.time()}
        name = f"{task}-{pid}-{time.time_ns()}"
        tmp = os.path.join(self.directory, f".{name}.tmp")
        with open(tmp, "w") as out:
            json.dump(record, out)
        os.replace(tmp, os.path.join(self.directory, f"{name}.json"))

    def attempts(self) -> dict[str, list[dict]]:
        """Every task's attempts, by key, in the order they started."""
        records = []
        for name in os.listdir(self.directory):
            if name.endswith(".json"):
                with open(os.path.join(self.directory, name)) as f:
                    records.append(json.load(f))
        out: dict[str, list[dict]] = {}
        for r in sorted(records, key=lambda r: r["at"]):
            out.setdefault(r.pop("key"), []).append(r)
        return out

    def remove(self) -> None:
        shutil.rmtree(self.directory, ignore_errors=True)
