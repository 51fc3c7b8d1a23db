"""Distributed rendering on Ray: ``python -m glint.ray render SCENES... --output-dir DIR``.

Frames (scene files) go to Ray tasks in batches (``glint._batches``: one frame a task at
first, then as many as take about a second); a task renders each frame's cameras with
``--threads`` threads (its Ray CPU request) and writes their images into the output directory
atomically (temporary file, then rename). With ``--tiles N`` a frame's cameras are split into N
regions on tile boundaries, one task each, and the driver puts the regions together and writes
the images.
Either way the images are those of ``glint render``, byte for byte: every pixel's samples
depend only on the scene, the pixel and the seed.

Faults: Ray retries the tasks of a worker that died (``--max-retries``); the ledger
(``glint._ledger``, files in a hidden directory of the output directory, removed at the end)
tells which were retried. A scene that fails to load or render is reported
with its error and the others go on. At the end every expected image is checked to exist;
``--resume`` skips frames whose images all exist already.

``--address auto`` or ``HOST:PORT`` (or ``RAY_ADDRESS`` in the environment, as ``ray job
submit`` sets it) joins a running cluster, whose workers must see the scene files and the output
directory at the same paths (a shared file system); the command then ends its process without
Ray's disconnect, which only costs time (``_exit_if_connected``). Without either, a local Ray
instance of its own is started, bound to 127.0.0.1, and stopped at the end, even where another
cluster runs on the machine.

``--keep-workers SECONDS`` (a running cluster only) renders on glint's kept workers
(``glint._kept``) instead of Ray tasks: worker processes that outlive the command, so that the
next command skips starting its own (most of a short command's cost).
"""

from __future__ import annotations

import argparse
import glob
import itertools
import json
import os
import sys
import time
from collections import deque
from typing import TYPE_CHECKING, Optional, Sequence

import glint

from . import _glint, _tasks
from ._batches import BatchSizer
from ._ledger import Ledger
from ._progress import Progress

if TYPE_CHECKING:
    import numpy as np

SCENE_EXTENSIONS = (".json", ".xml")


def scene_files(inputs: Sequence[str]) -> list[str]:
    """Scene files, directories of them (in name order) and quoted patterns, as ``glint render``
    takes them."""
    out: list[str] = []
    for p in inputs:
        if os.path.isdir(p):
            names = sorted(f for f in os.listdir(p) if f.lower().endswith(SCENE_EXTENSIONS))
            files = [os.path.join(p, f) for f in names if os.path.isfile(os.path.join(p, f))]
            if not files:
                raise SystemExit(f"error: {p}: the directory holds no .json or .xml scene files")
            out += files
        elif not os.path.exists(p) and any(c in p for c in "*?["):
            files = sorted(f for f in glob.glob(p) if os.path.isfile(f))
            if not files:
                raise SystemExit(f"error: {p}: no file matches")
            out += files
        else:
            out.append(p)
    return out


def _start_ray(address: Optional[str], num_cpus: Optional[int], quiet: bool) -> bool:
    """Connects to the cluster at ``address``, or starts a local one on 127.0.0.1; whether it
    started one (which the caller then stops)."""
    import ray

    common = {"log_to_driver": not quiet, "configure_logging": True, "logging_level": "warning"}
    if address:
        ray.init(address=address, **common)
        return False
    # address="local": a new instance even where a cluster already runs on this machine (which
    # ray.init would otherwise join, and then refuse num_cpus).
    ray.init(address="local", num_cpus=num_cpus, include_dashboard=False, _node_ip_address="127.0.0.1", **common)
    return True


class _Frame:
    """One scene file of the run: its tasks, what they wrote, and how it ended."""

    def __init__(self, path: str) -> None:
        self.path = path
        self.status = "pending"  # ok, failed, skipped, missing
        self.error: Optional[dict] = None
        self.outputs: list[str] = []
        # The tasks that render it: one (which may render other frames too), or one per tile.
        self.tasks: list[str] = []
        # Its own seconds in its task, and whether that task's worker read the scene file for it.
        self.result: dict = {}
        self.left = 0
        self.scene: Optional[glint.Scene] = None
        self.films: dict[int, np.ndarray] = {}
        self.tiles_left: dict[int, int] = {}

    def fail(self, error: dict) -> None:
        if self.status != "failed":
            self.status, self.error = "failed", error


def _load(frame: _Frame) -> Optional[glint.Scene]:
    """The frame's scene, loaded on the driver (for ``--resume`` and ``--tiles``)."""
    if frame.scene is None:
        try:
            frame.scene = glint.load(frame.path)
        except glint.SceneError as e:
            frame.fail(_tasks.error_record(e))
    return frame.scene


def run(
    scenes: Sequence[str],
    output_dir: str,
    *,
    address: Optional[str] = None,
    tiles: int = 1,
    report: Optional[str] = None,
    resume: bool = False,
    threads: int = 1,
    num_cpus: Optional[int] = None,
    max_retries: int = 3,
    quiet: bool = False,
    frames_per_task: Optional[int] = None,
    keep_workers: Optional[float] = None,
    disconnect: bool = True,
) -> dict:
    """Renders every frame of ``scenes`` on Ray into ``output_dir``; returns the report (also
    written to ``report`` as JSON when given). ``address``: a running cluster's (default
    ``RAY_ADDRESS``; neither: a local instance started and stopped here). ``frames_per_task``: that many frames a task
    instead of batches sized as the run goes (``glint._batches``). ``keep_workers``: render on
    glint's kept workers (``glint._kept``), which stay that many idle seconds for the next
    command (a running cluster only). ``disconnect=False`` leaves
    the connection to a running cluster (``address``) open, for a caller that ends its process
    right after without Ray's disconnect (``main``); a local cluster is always stopped."""
    started = time.time()
    address = address or os.environ.get("RAY_ADDRESS") or None
    if keep_workers is not None and (not address or keep_workers < 1):
        raise ValueError("keep_workers needs a running cluster (address) and at least 1 second")
    frames = [_Frame(p) for p in scene_files(scenes)]
    os.makedirs(output_dir, exist_ok=True)
    if resume:
        for f in frames:
            s = _load(f)
            if s is not None and all(os.path.exists(p) for p in s.expected_outputs(output_dir)):
                f.status, f.outputs = "skipped", s.expected_outputs(output_dir)
    todo = [f for f in frames if f.status == "pending"]
    progress = Progress(len(frames), quiet)
    for f in frames:
        if f.status != "pending":
            progress.frame_done(f.status != "failed")
    attempts, results, timing, local = {}, {}, {"render_s": 0.0, "first_task_started_s": None}, False
    if todo:
        attempts, results, timing, local = _render_on_ray(
            todo, output_dir, address, tiles, threads, num_cpus, max_retries, quiet, progress, frames_per_task,
            keep_workers, disconnect
        )
    progress.draw(final=True)
    # What killed workers left before their rename (hidden .NAME.tmp-PID-N files).
    stale = _glint.remove_stale_temp_files(output_dir)
    for f in frames:
        if f.status == "ok" and not all(os.path.exists(p) for p in f.outputs):
            f.status = "missing"
            f.error = {"message": "missing after the run: " + ", ".join(p for p in f.outputs if not os.path.exists(p))}
    result = _report(frames, attempts, results, started, timing, stale, local, address, tiles, threads)
    if report:
        _write_json(report, result)
    return result


def _render_on_ray(
    todo, output_dir, address, tiles, threads, num_cpus, max_retries, quiet, progress, batch, keep, disconnect
):
    """Renders the frames ``todo`` on Ray; returns every task's attempts (from the ledger), where
    each task's result came from, the timing (seconds from the first task's submission to the
    last result, and to the first attempt's start: the workers' start, as far as the nodes'
    clocks agree with the driver's; with kept workers, how many there were and how many an
    earlier command had started), and whether a local cluster was started (and stopped).
    Disconnects from a running cluster unless ``disconnect`` is false."""
    import ray

    local = _start_ray(address, num_cpus, quiet)
    try:
        ledger = Ledger(output_dir)
        try:
            render_start, results = time.time(), {}
            if keep:
                from ._kept import KeptWorkers

                workers = KeptWorkers(threads, keep, max_retries)
            else:
                workers = _Tasks(ray, threads, max_retries)
            if tiles <= 1:
                _frames_on_ray(ray, workers, ledger, todo, output_dir, threads, progress, batch, results)
            else:
                _tiles_on_ray(ray, workers, ledger, todo, output_dir, tiles, threads, progress, results)
            render_s = time.time() - render_start
            attempts = ledger.attempts()
            first = min((a["at"] for tries in attempts.values() for a in tries), default=None)
            timing = {"render_s": render_s, "first_task_started_s": None if first is None else first - render_start}
            if keep:
                timing["kept_workers"] = {"workers": workers.slots, "found_running": workers.found, "keep_s": keep}
        finally:
            ledger.remove()
    finally:
        # Stops the local cluster, or disconnects from the running one. Said here, not left to
        # Ray's exit hook, which first sleeps half a second for the workers' last log lines.
        if local or disconnect:
            ray.shutdown()
    return attempts, results, timing, local


class _Tasks:
    """Ray tasks asking for ``threads`` CPUs each, on the workers Ray starts for the job: what
    ``KeptWorkers`` is for a command without ``--keep-workers``."""

    def __init__(self, ray, threads: int, max_retries: int) -> None:
        options = {"num_cpus": threads, "max_retries": max_retries}
        self._tasks = {f.__name__: ray.remote(f).options(**options) for f in (_tasks.render_frames, _tasks.render_tile)}
        self.slots = max(1, int(ray.cluster_resources().get("CPU", 1) // threads))

    def submit(self, function: str, *args):
        return self._tasks[function].remote(*args)

    def done(self, ref) -> None:
        pass


def _frames_on_ray(ray, workers, ledger, todo, output_dir, threads, progress, batch, results) -> None:
    """Frames in batches (``glint._batches``), a few tasks queued per slot so that no worker waits
    for the driver between them."""
    slots = workers.slots
    sizer = BatchSizer(slots, batch)
    queue, pending, numbers = deque(todo), {}, itertools.count()
    while queue or pending:
        while queue and len(pending) < 2 * slots:
            frames = [queue.popleft() for _ in range(sizer.next(len(queue)))]
            key = frames[0].path if len(frames) == 1 else f"{frames[0].path} .. {frames[-1].path} ({len(frames)} frames)"
            ref = workers.submit("render_frames", ledger, next(numbers), key, [f.path for f in frames], output_dir, threads)
            pending[ref] = (key, frames)
            for f in frames:
                f.tasks = [key]
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            key, frames = pending.pop(ref)
            workers.done(ref)
            try:
                r = ray.get(ref)
            except Exception as e:  # the task raised, or its worker died more often than retried
                for f in frames:
                    f.fail({"message": f"{type(e).__name__}: {e}"})
                    progress.frame_done(False)
                continue
            results[key] = {"pid": r["pid"], "host": r["host"], "seconds": r["seconds"]}
            sizer.measured(len(frames), sum(x["seconds"] for x in r["frames"]))
            for f, x in zip(frames, r["frames"]):
                f.result = {k: x[k] for k in ("seconds", "loaded") if k in x}
                if x["ok"]:
                    f.outputs += x["outputs"]
                    f.status = "ok"
                else:
                    f.fail(x["error"])
                progress.frame_done(f.status == "ok")


def _tiles_on_ray(ray, workers, ledger, todo, output_dir, tiles, threads, progress, results) -> None:
    """Every camera of every frame in ``tiles`` regions, one task each, all submitted at once; the
    driver writes a frame's images once all its regions are in."""
    import numpy as np  # only here: the frames' driver needs no arrays

    pending: dict = {}
    for f in todo:
        s = _load(f)
        if s is None:
            progress.frame_done(False)
            continue
        for cam in s.cameras:
            regions = glint.split(cam.width, cam.height, tiles)
            f.films[cam.index] = np.zeros((cam.height, cam.width, 3), dtype=np.float32)
            f.tiles_left[cam.index] = len(regions)
            for r in regions:
                key = f"{f.path}#camera{cam.index}#{r[0]},{r[1]},{r[2]},{r[3]}"
                ref = workers.submit("render_tile", ledger, len(pending), key, f.path, cam.index, r, threads)
                pending[ref] = (f, key, (cam.index, r))
                f.tasks.append(key)
                f.left += 1
    while pending:
        ready, _ = ray.wait(list(pending), num_returns=1)
        for ref in ready:
            f, key, tile = pending.pop(ref)
            workers.done(ref)
            _collect_tile(ray, f, key, tile, ref, output_dir, results)
            f.left -= 1
            if f.left == 0:
                if f.status == "pending":
                    f.status = "ok"
                f.films.clear()
                progress.frame_done(f.status == "ok")


def _collect_tile(ray, f: _Frame, key: str, tile, ref, output_dir: str, results: dict) -> None:
    """Takes one finished tile into its frame, and writes the frame's images once all its regions
    are in."""
    try:
        r = ray.get(ref)
    except Exception as e:  # the task raised, or its worker died more often than retried
        f.fail({"message": f"{type(e).__name__}: {e}"})
        return
    results[key] = {k: r[k] for k in ("pid", "host", "seconds", "loaded") if k in r}
    if not r["ok"]:
        f.fail(r["error"])
        return
    ci, (x0, y0, x1, y1) = tile
    if ci not in f.films:
        return
    f.films[ci][y0:y1, x0:x1, :] = r["film"]
    f.tiles_left[ci] -= 1
    # Once every camera is in, all the frame's images are written (a frame writes all or none).
    if not any(f.tiles_left.values()) and f.status == "pending":
        try:
            for c in sorted(f.films):
                f.outputs += glint.write_images(f.scene, c, f.films[c], output_dir)
        except glint.SceneError as e:
            f.fail(_tasks.error_record(e))


def _report(frames, attempts, results, started, timing, stale, local, address, tiles, threads) -> dict:
    # Every task once, in the order of its first frame, with the frames it rendered.
    scenes_of: dict[str, list[str]] = {}
    for f in frames:
        for key in f.tasks:
            scenes_of.setdefault(key, []).append(f.path)
    tasks = [
        {
            "task": key,
            "scenes": paths,
            "attempts": len(attempts.get(key, [])),
            "processes": attempts.get(key, []),
            "result": results.get(key, {}),
        }
        for key, paths in scenes_of.items()
    ]
    count = lambda status: sum(1 for f in frames if f.status == status)  # noqa: E731
    return {
        "cluster": "local (127.0.0.1)" if local else address,
        "tiles": tiles,
        "threads_per_task": threads,
        "frames": len(frames),
        "rendered": count("ok"),
        "skipped": count("skipped"),
        "failed": count("failed") + count("missing"),
        "retried": [t["task"] for t in tasks if t["attempts"] > 1],
        "wall_s": time.time() - started,
        **timing,
        "stale_temp_files_removed": stale,
        "scenes": [
            {"scene": f.path, "status": f.status, "outputs": f.outputs, "error": f.error, "tasks": f.tasks, **f.result}
            for f in frames
        ],
        "tasks": tasks,
    }


def _write_json(path: str, data: dict) -> None:
    """Writes ``data`` to ``path`` atomically (temporary file, then rename)."""
    tmp = f"{path}.tmp-{os.getpid()}"
    with open(tmp, "w") as out:
        json.dump(data, out, indent=2)
        out.write("\n")
    os.replace(tmp, path)


def main(argv: Optional[Sequence[str]] = None, *, keep_connection: bool = False) -> int:
    """The command line; its exit status. ``keep_connection``: leave a running cluster's
    connection open (``run(disconnect=False)``) for the caller to end the process
    (``_exit_if_connected``), as ``python -m glint.ray`` does."""
    parser = argparse.ArgumentParser(prog="python -m glint.ray", description="Render scene files on a Ray cluster.")
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("render", help="render every frame (scene file) as a Ray task")
    r.add_argument("scenes", nargs="+", metavar="SCENE", help="scene files, directories of them, or quoted patterns")
    r.add_argument("--output-dir", "-o", required=True, metavar="DIR", help="where the images go (seen by every node)")
    r.add_argument(
        "--address",
        metavar="auto|ADDR",
        help="a running cluster (default: $RAY_ADDRESS; without it, start a local one on 127.0.0.1)",
    )
    r.add_argument("--tiles", type=int, default=1, metavar="N", help="split each camera's image into N tasks")
    r.add_argument(
        "--frames-per-task",
        type=int,
        metavar="N",
        help="frames one task renders (default: batches of about a second each, sized as the run goes)",
    )
    r.add_argument("--report", metavar="FILE.json", help="write what ran where, retries and times as JSON")
    r.add_argument("--resume", action="store_true", help="skip frames whose images all exist already")
    r.add_argument("--threads", type=int, default=1, metavar="N", help="render threads (and Ray CPUs) per task")
    r.add_argument("--num-cpus", type=int, metavar="N", help="CPUs of the local cluster (default: all)")
    r.add_argument("--max-retries", type=int, default=3, metavar="N", help="retries of a task whose worker died")
    r.add_argument(
        "--keep-workers",
        type=float,
        metavar="SECONDS",
        help="with --address: render on glint's own worker processes, kept for the next command until idle "
        "that long (they ask Ray for no CPUs); later commands skip starting workers",
    )
    r.add_argument("--quiet", "-q", action="store_true", help="no progress bar")
    args = parser.parse_args(argv)
    if args.tiles < 1 or args.threads < 1 or (args.frames_per_task is not None and args.frames_per_task < 1):
        parser.error("--tiles, --threads and --frames-per-task must be at least 1")
    if args.keep_workers is not None:
        if args.keep_workers < 1:
            parser.error("--keep-workers must be at least 1 second")
        if not (args.address or os.environ.get("RAY_ADDRESS")):
            parser.error("--keep-workers needs a running cluster (--address or RAY_ADDRESS): a local one stops at the end")
    result = run(
        args.scenes,
        args.output_dir,
        address=args.address,
        tiles=args.tiles,
        report=args.report,
        resume=args.resume,
        threads=args.threads,
        num_cpus=args.num_cpus,
        max_retries=args.max_retries,
        quiet=args.quiet,
        frames_per_task=args.frames_per_task,
        keep_workers=args.keep_workers,
        disconnect=not keep_connection,
    )
    for s in result["scenes"]:
        if s["status"] in ("failed", "missing"):
            error = s["error"] or {}
            print(f"error: {s['scene']}: {error.get('text') or error.get('message')}", file=sys.stderr)
    print(
        f"{result['rendered']} rendered, {result['skipped']} skipped, {result['failed']} failed of {result['frames']} "
        f"frame(s) in {result['wall_s']:.1f} s; retried: {', '.join(result['retried']) or 'none'}",
        file=sys.stderr,
    )
    return 1 if result["failed"] else 0


def _exit_if_connected(code: int) -> None:
    """Ends the process now if it is still connected to a running cluster: every image, the
    report and the summary are written, and Ray's disconnect would only add its own 0.3 s (a
    quarter of a second of it waiting for its server's polling thread to wake). The raylet sees
    the driver leave, ends the job and stops its workers as it does after a disconnect."""
    ray = sys.modules.get("ray")
    if ray is None or not ray.is_initialized():
        return
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":
    status = main(keep_connection=True)
    _exit_if_connected(status)
    sys.exit(status)
