"""glint.ray on a local cluster: a worker killed in the middle of a run loses no frame, the
retried tasks are named in the report, a broken scene is reported without sinking the batch,
and --resume skips what is done."""

from __future__ import annotations

import contextlib
import json
import os
import pathlib
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time

import pytest
from conftest import REPO, SHOWCASE, cli_render, have_ray, make_frames, same_files

pytestmark = pytest.mark.skipif(bool(have_ray()), reason=have_ray() or "ray is available")


def descendants(pid: int) -> list[int]:
    """The processes below `pid` (Linux /proc)."""
    children: dict[int, list[int]] = {}
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            stat = pathlib.Path(f"/proc/{d}/stat").read_text()
        except OSError:
            continue
        ppid = int(stat.rsplit(")", 1)[1].split()[1])
        children.setdefault(ppid, []).append(int(d))
    out, todo = [], [pid]
    while todo:
        for c in children.get(todo.pop(), []):
            out.append(c)
            todo.append(c)
    return out


def cmdline(pid: int) -> str:
    try:
        return pathlib.Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
    except OSError:
        return ""


def glint_ray(*args: str) -> list[str]:
    return [sys.executable, "-m", "glint.ray", "render", *args]


def test_a_killed_worker_loses_no_frame(tmp_path, glint_bin):
    frames = make_frames(tmp_path / "scenes", 40, size="160 100", spp=8)
    broken = tmp_path / "scenes" / "frame_broken.json"
    broken.write_text('{"Scene": {"Cameras": ')
    cli_render(glint_bin, frames, tmp_path / "cli")
    out, report = tmp_path / "ray", tmp_path / "report.json"
    scenes = str(tmp_path / "scenes")
    cmd = glint_ray(scenes, "--output-dir", str(out), "--num-cpus", "2", "--report", str(report), "-q")
    run = subprocess.Popen(cmd, cwd=REPO)
    try:
        # Wait until some frames are written and a worker is rendering one (named after its frame
        # once the ledger has its attempt), then kill that worker.
        killed = None
        while killed is None and run.poll() is None:
            done = len(list(out.glob("frame_*.png"))) if out.exists() else 0
            busy = [p for p in descendants(run.pid) if cmdline(p).startswith("ray::render_frame frame_")]
            if done >= 4 and busy:
                os.kill(busy[0], signal.SIGKILL)
                killed = busy[0]
            time.sleep(0.05)
        assert killed is not None, "the run ended before a worker could be killed: make the frames slower"
        assert run.wait(timeout=300) == 1  # the broken scene fails the run, and only it
    finally:
        if run.poll() is None:
            run.kill()
    r = json.loads(report.read_text())
    assert r["frames"] == 41 and r["rendered"] == 40 and r["failed"] == 1
    assert 0 <= r["first_task_started_s"] <= r["render_s"]
    failed = [s for s in r["scenes"] if s["status"] == "failed"]
    assert failed[0]["scene"] == str(broken) and failed[0]["error"]["line"] == 1
    # Frames went in batches once a frame's time was known (glint._batches), each in one task.
    assert sorted(p for t in r["tasks"] for p in t["scenes"]) == sorted(s["scene"] for s in r["scenes"])
    assert max(len(t["scenes"]) for t in r["tasks"]) > 1
    assert r["retried"], "the killed worker's task is not named as retried"
    retried = [t for t in r["tasks"] if t["task"] in r["retried"]]
    assert any(p["pid"] == killed for t in retried for p in t["processes"])
    # Every task says where its result came from and how long it took; a retried one, not from
    # the killed process.
    assert all(t["result"]["seconds"] > 0 for t in r["tasks"])
    assert all(t["result"]["pid"] != killed for t in retried)
    assert same_files(out, tmp_path / "cli") == []
    assert not [p.name for p in out.iterdir() if p.name.startswith(".")], "a temporary file was left"

    # A rerun with --resume renders nothing again.
    again = subprocess.run(glint_ray(*map(str, frames), "--output-dir", str(out), "--num-cpus", "2", "--resume",
                                     "--report", str(report), "-q"), cwd=REPO, timeout=300)
    assert again.returncode == 0
    r = json.loads(report.read_text())
    assert (r["skipped"], r["rendered"], r["tasks"]) == (40, 0, [])


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def workers_of(raylet: int) -> list[int]:
    """The raylet's worker processes: Ray's task workers (named after their script, or after
    their task while they run one) and glint's kept workers (named after their actor class, or
    after their frame while they render one)."""
    names = ("ray::KeptWorker", "ray::render_frame", "ray::render_tile")
    return [p for p in descendants(raylet) if "default_worker.py" in cmdline(p) or cmdline(p).startswith(names)]


@contextlib.contextmanager
def running_cluster(tmp_path: pathlib.Path):
    """A Ray head of its own with 2 CPUs, as `ray start` makes one: its address, its raylet's pid
    and the environment its jobs need (Ray's token: Ray 2.61 turns token authentication on by
    default, and `ray start` needs a token that a local `ray.init` would have made on its own).
    It is stopped at the end."""
    port = free_port()
    ray_cli = os.path.join(os.path.dirname(sys.executable), "ray")
    # Ray's sockets are named under its temporary directory, in at most 107 bytes: not tmp_path.
    ray_tmp = tempfile.mkdtemp(prefix="glint-ray-")
    token = pathlib.Path(ray_tmp) / "auth_token"
    token.write_text(secrets.token_hex(32))
    env = {**os.environ, "RAY_AUTH_TOKEN_PATH": str(token)}
    log = open(tmp_path / "head.log", "w")
    # --block keeps the head in this process's child: terminating it stops the cluster it started
    # (and no other cluster of this machine, as `ray stop` would).
    head = subprocess.Popen([ray_cli, "start", "--head", "--block", "--num-cpus", "2", "--port", str(port),
                             "--node-ip-address", "127.0.0.1", "--include-dashboard", "false",
                             "--temp-dir", ray_tmp], stdout=log, stderr=subprocess.STDOUT, env=env)
    try:
        deadline = time.time() + 120
        while not [p for p in descendants(head.pid) if "raylet" in cmdline(p).split(" ")[0]]:
            started = head.poll() is None and time.time() < deadline
            assert started, "the Ray head did not start: " + (tmp_path / "head.log").read_text()[-2000:]
            time.sleep(0.2)
        raylet = next(p for p in descendants(head.pid) if "raylet" in cmdline(p).split(" ")[0])
        yield f"127.0.0.1:{port}", raylet, env
    finally:
        head.terminate()
        try:
            head.wait(timeout=60)
        except subprocess.TimeoutExpired:
            head.kill()
        log.close()
        shutil.rmtree(ray_tmp, ignore_errors=True)


def wait_for_no_workers(raylet: int, what: str, seconds: float = 30) -> None:
    deadline = time.time() + seconds
    while workers_of(raylet):
        assert time.time() < deadline, f"{what}: workers still run: {workers_of(raylet)}"
        time.sleep(0.2)


def test_a_running_cluster_ends_each_job(tmp_path, glint_bin):
    """On a running cluster (--address) the command ends its process without Ray's disconnect:
    every image and the report are written first, the exit status is the run's, and the raylet
    ends the job and stops its workers all the same; a second job starts its own."""
    frames = make_frames(tmp_path / "scenes", 6, size="64 40", spp=2)
    cli_render(glint_bin, frames, tmp_path / "cli")
    with running_cluster(tmp_path) as (address, raylet, env):
        # The second job has a broken scene too: its exit status is still the run's.
        broken = tmp_path / "broken.json"
        broken.write_text('{"Scene": ')
        for job, extra, status, summary in (("first", [], 0, "0 failed of 6"), ("second", [broken], 1, "1 failed of 7")):
            out, report = tmp_path / job, tmp_path / f"{job}.json"
            run = subprocess.run(glint_ray(*map(str, frames + extra), "--output-dir", str(out), "--address",
                                           address, "--report", str(report), "-q"),
                                 cwd=REPO, timeout=300, capture_output=True, text=True, env=env)
            assert run.returncode == status, run.stderr
            assert f"6 rendered, 0 skipped, {summary} frame(s)" in run.stderr
            assert json.loads(report.read_text())["rendered"] == 6
            assert same_files(out, tmp_path / "cli") == []
            wait_for_no_workers(raylet, f"the {job} job's")


def test_kept_workers_serve_the_next_command(tmp_path, glint_bin):
    """--keep-workers: the first command starts glint's workers (one per CPU), the next finds
    them and renders in the same processes, a frame whose file changed in between is rendered
    as it is now, and the workers end once idle for the last command's seconds."""
    frames = make_frames(tmp_path / "scenes", 6, size="64 40", spp=2)
    cli_render(glint_bin, frames, tmp_path / "cli")
    with running_cluster(tmp_path) as (address, raylet, env):
        processes = []
        for job, keep in (("first", "60"), ("second", "1")):
            if job == "second":
                # A scene file changed between the commands: the worker that kept it loads it again.
                text = frames[0].read_text().replace('"ImageResolution": "64 40"', '"ImageResolution": "48 40"')
                frames[0].write_text(text)
                shutil.rmtree(tmp_path / "cli")
                cli_render(glint_bin, frames, tmp_path / "cli")
            out, report = tmp_path / job, tmp_path / f"{job}.json"
            run = subprocess.run(glint_ray(*map(str, frames), "--output-dir", str(out), "--address", address,
                                           "--keep-workers", keep, "--report", str(report), "-q"),
                                 cwd=REPO, timeout=300, capture_output=True, text=True, env=env)
            assert run.returncode == 0, run.stderr
            r = json.loads(report.read_text())
            assert r["rendered"] == 6
            assert r["kept_workers"] == {"workers": 2, "found_running": 0 if job == "first" else 2, "keep_s": float(keep)}
            assert same_files(out, tmp_path / "cli") == [], job
            processes.append({p["pid"] for t in r["tasks"] for p in t["processes"]})
            if job == "first":
                # The job has ended; its workers stay.
                time.sleep(3)
                assert set(workers_of(raylet)) >= processes[0], (workers_of(raylet), processes[0])
        assert processes[1] <= processes[0], processes
        # Idle for a second (the last command's), they end.
        wait_for_no_workers(raylet, "kept workers idle for 1 s")


def test_kept_workers_need_a_running_cluster(tmp_path):
    """A local cluster stops at the end of its command: nothing could keep its workers."""
    env = {k: v for k, v in os.environ.items() if k != "RAY_ADDRESS"}
    for keep, why in (("30", "needs a running cluster"), ("0.5", "at least 1 second")):
        extra = [] if keep == "30" else ["--address", "127.0.0.1:1"]
        run = subprocess.run(glint_ray(str(SHOWCASE), "--output-dir", str(tmp_path), "--keep-workers", keep, *extra),
                             cwd=REPO, timeout=120, capture_output=True, text=True, env=env)
        assert run.returncode == 2 and why in run.stderr, run.stderr
