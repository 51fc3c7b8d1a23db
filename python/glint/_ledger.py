"""The ledger of a ``glint.ray`` run: every attempt of every task says, when it starts, on which
process and host it runs, so that the driver can tell which tasks Ray retried after their
worker died (Ray retries them itself, ``max_retries``).

An attempt is one small file in a hidden directory of the output directory, which every worker
sees already (it writes its frames there): no actor, so no process of its own to start before
the first task can begin (about half a second on a 2-core machine), and no call to wait for.
Each file is written under a temporary name and renamed, so the driver reads whole records
only; the driver removes the directory at the end. A driver that was killed cannot: the next
run into the same output directory removes the directories whose driver (named in their
``owner`` file) no longer runs on its machine.
"""

from __future__ import annotations

import json
import os
import shutil
import socket
import tempfile
import time

PREFIX = ".glint-ray-attempts-"


class Ledger:
    """The attempts of one run, in ``directory`` (a pickle of this is just the path)."""

    def __init__(self, output_dir: str) -> None:
        remove_stale(output_dir)
        self.directory = tempfile.mkdtemp(prefix=PREFIX, dir=output_dir)
        with open(os.path.join(self.directory, "owner"), "w") as out:
            json.dump({"host": socket.gethostname(), "pid": os.getpid()}, out)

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


def remove_stale(output_dir: str) -> list[str]:
    """Removes the ledgers in ``output_dir`` that killed drivers of this machine left; returns
    their names."""
    removed = []
    for name in os.listdir(output_dir):
        path = os.path.join(output_dir, name)
        if not name.startswith(PREFIX) or not os.path.isdir(path):
            continue
        try:
            with open(os.path.join(path, "owner")) as f:
                owner = json.load(f)
        except (OSError, ValueError):
            continue  # being made right now, or not ours
        if owner.get("host") == socket.gethostname() and not _running(int(owner.get("pid", 0))):
            shutil.rmtree(path, ignore_errors=True)
            removed.append(name)
    return removed


def _running(pid: int) -> bool:
    if pid <= 0:
        return False
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        pass  # another user's process: running
    return True
