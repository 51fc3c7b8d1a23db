"""glint.ray's ledger (files, no Ray needed): attempts in the order they started, and the
directories that killed drivers left removed by the next run, but only those."""

from __future__ import annotations

import json
import os
import socket
import subprocess
import sys

from glint._ledger import PREFIX, Ledger, remove_stale


def test_attempts_come_back_by_task_in_start_order(tmp_path):
    ledger = Ledger(str(tmp_path))
    ledger.started(0, "a.json", 11, "h1")
    ledger.started(1, "b.json .. c.json (2 frames)", 12, "h1")
    ledger.started(0, "a.json", 13, "h2")  # a's retry, on another process
    # A record a killed worker left half-written is under its temporary name: never read.
    with open(os.path.join(ledger.directory, ".0-14-1.tmp"), "w") as out:
        out.write('{"key": "a.js')
    got = ledger.attempts()
    assert [(a["pid"], a["host"]) for a in got["a.json"]] == [(11, "h1"), (13, "h2")]
    assert [a["pid"] for a in got["b.json .. c.json (2 frames)"]] == [12]
    ledger.remove()
    assert os.listdir(tmp_path) == []


def test_a_killed_drivers_ledger_is_removed_by_the_next_run(tmp_path):
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
    owners = {
        "dead": {"host": socket.gethostname(), "pid": int(dead.stdout)},
        "alive": {"host": socket.gethostname(), "pid": os.getpid()},
        "elsewhere": {"host": socket.gethostname() + "-other", "pid": int(dead.stdout)},
    }
    for name, owner in owners.items():
        (tmp_path / (PREFIX + name)).mkdir()
        (tmp_path / (PREFIX + name) / "owner").write_text(json.dumps(owner))
    (tmp_path / (PREFIX + "unowned")).mkdir()  # being made by a driver right now
    assert remove_stale(str(tmp_path)) == [PREFIX + "dead"]
    assert sorted(os.listdir(tmp_path)) == sorted(PREFIX + n for n in ("alive", "elsewhere", "unowned"))
