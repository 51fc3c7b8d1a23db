"""Kept workers (``--keep-workers SECONDS``): glint's own worker processes on a running cluster,
which outlive the command that started them, so that the next command finds them started.

Ray's task workers belong to one job: every command's tasks wait for new processes, each
importing Ray (0.45-0.8 s on two cores), which is most of the cost of a short command. Kept
workers are Ray actors instead, detached (they outlive their job) and named after the package's
version, the threads they render with, their node and their number, so that every command finds
them by name (``get_if_exists``), one per ``threads`` CPUs of every node. Each ends itself once
no command has used it for the seconds the last command asked for.

They ask Ray for no CPUs, so idle ones hold back no other work of the cluster; glint gives each
at most two calls at a time, and each renders one call after the other with its threads, so
glint alone never runs more renders on a node than it has CPUs for (Ray's own tasks beside them
can). A worker killed in a call is started again by Ray and the call retried
(``max_task_retries``), each attempt in the ledger as a task's is. A worker that has ended
itself between a command finding it and calling it is made again, once.

Every command starts by greeting each worker (``hello``): a worker that last served another
command drops the scenes, meshes and images it holds, so that a long-lived process does not
grow with every scene it ever rendered (and it could not render a file as it was before it
changed: the library's cache keys hold each file's stamp, and the scenes kept here their
modification time).
"""

from __future__ import annotations

import os
import socket
import threading
import time

import ray

import glint

from . import _glint, _tasks

NAMESPACE = "glint"


class KeptWorker:
    """One kept worker (made a detached Ray actor by ``KeptWorkers``; ``ray::KeptWorker`` in ps
    between calls)."""

    def __init__(self, keep_s: float) -> None:
        self._keep_s = keep_s
        self._last = time.monotonic()
        self._busy = 0
        self._run = None
        self._lock = threading.Lock()
        threading.Thread(target=self._watch, name="glint-keep", daemon=True).start()

    def _watch(self) -> None:
        """Ends this worker once it has been idle for the seconds the last command asked for."""
        while True:
            time.sleep(min(1.0, max(0.05, self._keep_s / 4)))
            with self._lock:
                idle = self._busy == 0 and time.monotonic() - self._last > self._keep_s
            if idle:
                # Not a crash (which Ray would restart): the actor is killed for good, and its
                # name is free for the next command to make a new one.
                ray.kill(ray.get_runtime_context().current_actor, no_restart=True)
                return

    def _call(self, work, *args):
        with self._lock:
            self._busy += 1
            self._last = time.monotonic()
        try:
            return work(*args)
        finally:
            with self._lock:
                self._busy -= 1
                self._last = time.monotonic()

    def hello(self, run: str, keep_s: float) -> dict:
        """The command ``run`` starts using this worker, which it keeps for ``keep_s`` idle
        seconds from now on; where the worker runs and whether it served ``run``'s predecessor."""
        with self._lock:
            self._keep_s = keep_s
            self._last = time.monotonic()
            fresh = self._run is None
            if self._run != run:
                _tasks.forget_scenes()
                _glint.clear_cache()
                self._run = run
        return {"pid": os.getpid(), "host": socket.gethostname(), "version": glint.__version__, "fresh": fresh}

    def render_frames(self, *args) -> dict:
        return self._call(_tasks.render_frames, *args)

    def render_tile(self, *args) -> dict:
        return self._call(_tasks.render_tile, *args)


class KeptWorkers:
    """The kept workers of a run: found or made on every node with at least ``threads`` CPUs,
    given calls so that none has more than two at a time."""

    def __init__(self, threads: int, keep_s: float, max_retries: int) -> None:
        from ray.util.scheduling_strategies import NodeAffinitySchedulingStrategy

        self._actor = ray.remote(KeptWorker)
        self._threads, self._keep_s, self._max_retries = threads, keep_s, max_retries
        self._run = f"{socket.gethostname()}-{os.getpid()}-{time.time()}"
        self._names: list[tuple[str, object]] = []
        for node in ray.nodes():
            cpus = int(node.get("Resources", {}).get("CPU", 0) // threads)
            if not node.get("Alive") or cpus < 1:
                continue
            # Soft: a worker whose node is gone starts again elsewhere.
            where = NodeAffinitySchedulingStrategy(node["NodeID"], soft=True)
            for k in range(cpus):
                self._names.append((f"glint-{glint.__version__}-t{threads}-{node['NodeID'][:16]}-{k}", where))
        if not self._names:
            raise RuntimeError(f"no node of the cluster has {threads} CPU(s) for a kept worker")
        self.workers = [self._get(name, where) for name, where in self._names]
        hellos = [w.hello.remote(self._run, self._keep_s) for w in self.workers]
        self.greetings = [self._greeted(i, ref) for i, ref in enumerate(hellos)]
        self._load = [0] * len(self.workers)
        self._of: dict = {}

    def _get(self, name: str, where):
        return self._actor.options(
            name=name,
            namespace=NAMESPACE,
            lifetime="detached",
            get_if_exists=True,
            num_cpus=0,
            max_restarts=-1,
            max_task_retries=self._max_retries,
            scheduling_strategy=where,
        ).remote(self._keep_s)

    def _greeted(self, i: int, hello) -> dict:
        """Worker ``i``'s answer to ``hello``; the worker made again (once) if it ended itself
        since it was found."""
        try:
            return ray.get(hello)
        except ray.exceptions.RayActorError:
            self.workers[i] = self._get(*self._names[i])
            return ray.get(self.workers[i].hello.remote(self._run, self._keep_s))

    @property
    def slots(self) -> int:
        return len(self.workers)

    @property
    def found(self) -> int:
        """How many were running already (kept by an earlier command)."""
        return sum(1 for g in self.greetings if not g["fresh"])

    def submit(self, method: str, *args):
        """Calls ``method`` on the least busy worker; the call's object ref."""
        i = min(range(len(self.workers)), key=self._load.__getitem__)
        ref = getattr(self.workers[i], method).remote(*args)
        self._load[i] += 1
        self._of[ref] = i
        return ref

    def done(self, ref) -> None:
        """The call ``ref`` has ended (its result taken)."""
        self._load[self._of.pop(ref)] -= 1
