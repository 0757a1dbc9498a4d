"""The Ray backend: one population's evaluations spread over the workers of a Ray cluster.

How it keeps the results of the local backend, bit for bit:

- every row travels with its own episode seeds (computed by the runner per generation, phase,
  row and episode), and a problem's value for a row never depends on the other rows of its
  batch; so the split into chunks, the worker a chunk lands on and the number of retries
  change where a number is computed, never the number;
- the genome matrix goes once per call into Ray's object store (``ray.put``); a chunk is a
  row range of it plus its rows' seeds.

Workers are Ray actors, one per CPU (or ``workers``), each of which builds the problem from
its :class:`~evobrains.tasks.ProblemSpec` once and warms its compiled kernels once
(numba's on-disk cache makes later workers on the same node cheap). Chunks are handed out from
a queue, at most two in flight per actor, so a slow or lost worker holds up little.

Faults: a chunk whose actor dies (a node lost, a worker killed) or runs past
``task_timeout_s`` goes back on the queue for the surviving actors, and a replacement actor
is started wherever the cluster has room; a chunk lost more than ``max_retries`` times, or a
cluster with no live node left, raises :class:`ClusterLost`, which the runner turns into a
checkpoint of the last completed generation and the CLI into one line and exit status 75.
The first workers get ``START_GRACE_S`` (or ``task_timeout_s`` if longer) to come up: a
loaded node can take seconds to start a process and load the kernels.

``ray`` is imported only when a RayEvaluator is made, so this module (and ClusterLost) imports
without the ``evobrains[ray]`` extra.
"""

from __future__ import annotations

import concurrent.futures
import logging
import math
import os
import time
from collections import deque
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..params import ConfigError
from ..tasks.problem import Problem, ProblemSpec
from .base import Evaluator, descriptor_count, evaluate_columns, split_columns

__all__ = [
    "ClusterLost",
    "RayEvaluator",
    "import_ray",
    "connect",
    "cluster_alive",
    "EXIT_CLUSTER_LOST",
]

#: exit status of the CLI when the cluster went away (sysexits' EX_TEMPFAIL: try again later)
EXIT_CLUSTER_LOST = 75

_NEEDS_EXTRA = "backend 'ray' needs the extra: pip install 'evobrains[ray]'"
_DEPTH = 2  # chunks in flight per actor: one running, one queued, so no idle gap between them
_CHUNKS_PER_WORKER = 4  # automatic chunking: balance against per-task overhead (~1 ms)
_POLL_S = 0.5
# the first workers of an evaluator may take this long to come up (a process start, the
# imports, loading or compiling the kernels), whatever task_timeout_s says: that timeout is
# for a worker that was running and stopped answering, not for a slow start on a busy node
START_GRACE_S = 120.0


class ClusterLost(RuntimeError):
    """The Ray cluster (or every worker it could give) is gone; resume the run later."""


def import_ray() -> Any:
    """``ray``, or one ConfigError line saying how to install it."""
    try:
        import ray
    except ImportError:
        raise ConfigError(_NEEDS_EXTRA) from None
    return ray


def connect(address: str, num_cpus: int) -> bool:
    """Connect this process to Ray; True when it started (and so must shut down) Ray.

    An existing connection (a user's own ``ray.init``, or code already running inside a Ray
    task) is used as it is. With an address ('auto' or HOST:PORT) it connects and, on
    shutdown, only disconnects: a cluster is never stopped by us. With no address it starts a
    private local instance with ``num_cpus`` CPUs (0 = all), without the dashboard.
    """
    ray = import_ray()
    if ray.is_initialized():
        return False
    common = {"log_to_driver": False, "logging_level": logging.WARNING, "configure_logging": True}
    try:
        if address:
            ray.init(address=address, **common)
        else:
            # address="local" ignores a RAY_ADDRESS in the environment: no address means ours
            ray.init(
                address="local",
                num_cpus=num_cpus or os.cpu_count() or 1,
                include_dashboard=False,
                **common,
            )
    except ConnectionError as e:
        raise ClusterLost(f"evaluation.address: cannot connect to Ray at {address!r} ({e})") from e
    return True


def cluster_alive(ray: Any, timeout_s: float = 10.0) -> bool:
    """Whether the cluster is there: this process's own node, and so its raylet, alive.

    Asked of the GCS, never of the local raylet: when that raylet is gone, the next call that
    needs it (``ray.put``, ``ray.get`` of a stored object) makes Ray end this process with
    status 1, before any exception could reach us. So the backend asks this first.
    """
    # ray.nodes() can block on a dead GCS: ask from a thread and give up after timeout_s
    pool = concurrent.futures.ThreadPoolExecutor(1)
    try:
        nodes = pool.submit(ray.nodes).result(timeout=timeout_s)
        me = ray.get_runtime_context().get_node_id()
    except Exception:  # noqa: BLE001 - any failure to ask means: no cluster to talk to
        return False
    finally:
        pool.shutdown(wait=False)
    return any(n.get("Alive") and n.get("NodeID") == me for n in nodes)


class _Worker:
    """The actor body: one problem, built and warmed once, evaluating row ranges."""

    def __init__(self, spec: ProblemSpec, threads: int) -> None:
        from ..tasks import build_problem

        self.threads = threads
        self._set_threads()
        self.problem = build_problem(spec)
        layout = self.problem.layout
        # Warm the compiled kernels here, once per actor, not on the first chunk: the
        # midpoint genome is valid for every layout and one episode compiles the same
        # specialisations (types, not sizes) as a full chunk.
        mid = ((np.asarray(layout.low) + np.asarray(layout.high)) / 2.0)[None, :]
        self.problem.evaluate(mid.astype(np.float64), np.zeros((1, 1), dtype=np.uint64))

    def _set_threads(self) -> None:
        # numba's thread count is per calling thread: set it wherever Ray runs our methods
        import numba

        numba.set_num_threads(max(1, min(self.threads, numba.config.NUMBA_NUM_THREADS)))

    def ready(self) -> tuple[str, int]:
        import ray

        return ray.get_runtime_context().get_node_id(), os.getpid()

    def evaluate(self, genomes: np.ndarray, start: int, stop: int, seeds: np.ndarray,
                 descriptors: bool = False) -> Any:  # fmt: skip
        # Arrays from the object store are read-only; a private copy keeps the kernels'
        # signatures (and numba's cache) the same as the local backend's.
        self._set_threads()
        rows = np.array(genomes[start:stop], dtype=np.float64, order="C")
        return evaluate_columns(self.problem, rows, np.array(seeds, dtype=np.uint64), descriptors)


@dataclass
class _Actor:
    handle: Any
    ready_ref: Any
    ready: bool = False
    node: str = ""
    inflight: deque = field(default_factory=deque)  # (ref, chunk index)
    head_since: float = 0.0  # when the chunk at the head of inflight started to run


class RayEvaluator(Evaluator):
    """``evaluator(genomes, seeds) -> (N, K)`` on a Ray cluster; same numbers as local.

    ``stats`` counts chunks, chunks lost and retried, and actors started and lost (tests and
    benchmarks read it).
    """

    def __init__(self, spec: ProblemSpec, evaluation: Any, problem: Problem) -> None:
        self.ray = import_ray()
        self.problem = problem
        self.spec = spec
        self.chunk_size = int(getattr(evaluation, "chunk_size", 0))
        self.timeout_s = float(getattr(evaluation, "task_timeout_s", 600.0))
        self.max_retries = int(getattr(evaluation, "max_retries", 3))
        threads = int(getattr(evaluation, "threads", 0))
        requested = int(getattr(evaluation, "workers", 0))
        self._owns_ray = connect(str(getattr(evaluation, "address", "") or ""), requested)
        self._closed = False
        # one CPU per actor, so numba's threads stay within what Ray gave the actor
        self._threads = threads or 1
        if requested:
            self.workers = requested
        else:
            cpus = self.ray.cluster_resources().get("CPU", 0)
            self.workers = max(1, int(cpus))
        self._cls = self.ray.remote(num_cpus=1, max_restarts=0, max_task_retries=0)(_Worker)
        self._actors: list[_Actor] = []
        self.stats = {"calls": 0, "chunks": 0, "lost_chunks": 0, "actors": 0, "actors_lost": 0}
        self._started = False  # has any worker come up yet (START_GRACE_S until then)
        for _ in range(self.workers):
            self._start_actor()

    # -- actors ----------------------------------------------------------------------------

    def _start_actor(self) -> None:
        # the spec by value: small, and an object the driver owns in the store is one more
        # thing Ray must recover (or give up on) when the driver's node goes
        handle = self._cls.remote(self.spec, self._threads)
        self._actors.append(_Actor(handle, handle.ready.remote()))
        self.stats["actors"] += 1

    def _collect_ready(self, timeout: float) -> None:
        """Mark actors whose start finished; raise on a start that failed in our code."""
        ray = self.ray
        starting = {a.ready_ref: a for a in self._actors if not a.ready}
        if not starting:
            return
        done, _ = ray.wait(list(starting), num_returns=len(starting), timeout=timeout)
        for ref in done:
            actor = starting[ref]
            try:
                actor.node, _pid = ray.get(ref)
                actor.ready = True
                self._started = True
            except ray.exceptions.RayActorError as e:
                if e.actor_init_failed:  # building the problem failed: not a fault to retry
                    lines = [x for x in str(e).splitlines() if x.strip()]
                    raise RuntimeError(
                        f"ray: a worker could not build task {self.spec.task!r} (is the same "
                        f"evobrains installed on every node?): {lines[-1] if lines else e}"
                    ) from None
                self._lose(actor, deque())

    def _lose(self, actor: _Actor, pending: deque) -> None:
        """Forget a dead (or hung) actor, requeue its chunks, start a replacement."""
        if actor not in self._actors:
            return
        self._actors.remove(actor)
        self.stats["actors_lost"] += 1
        try:
            self.ray.kill(actor.handle, no_restart=True)
        except Exception:  # noqa: BLE001 - already gone
            pass
        for _ref, ci in actor.inflight:
            self._attempts[ci] += 1
            self.stats["lost_chunks"] += 1
            if self._attempts[ci] > self.max_retries:
                a, b = self._chunks[ci]
                raise ClusterLost(
                    f"ray: rows {a}..{b - 1} were lost {self._attempts[ci]} times "
                    f"(evaluation.max_retries = {self.max_retries})"
                )
            pending.appendleft(ci)
        actor.inflight.clear()
        if not cluster_alive(self.ray):
            raise ClusterLost("ray: the cluster is gone (this driver's node is not alive)")
        self._start_actor()

    # -- evaluation ------------------------------------------------------------------------

    def _rows_per_chunk(self, n: int) -> int:
        if self.chunk_size:
            return self.chunk_size
        return max(1, math.ceil(n / (self.workers * _CHUNKS_PER_WORKER)))

    def __call__(self, genomes: np.ndarray, seeds: np.ndarray, *,
                 descriptors: bool = False) -> Any:  # fmt: skip
        if self._closed:
            raise RuntimeError("RayEvaluator is closed")
        genomes = np.ascontiguousarray(genomes, dtype=np.float64)
        n = len(genomes)
        seeds = np.asarray(seeds, dtype=np.uint64)
        K = seeds.shape[1] if seeds.ndim == 2 else 1
        width = K + (descriptor_count(self.problem) if descriptors else 0)
        if n == 0:  # as the local backend: (0, K)
            return split_columns(np.zeros((0, width)), K, descriptors)
        seeds = seeds.reshape(n, -1)
        out = np.empty((n, width), dtype=np.float64)
        ray = self.ray
        step = self._rows_per_chunk(n)
        self._chunks = [(a, min(a + step, n)) for a in range(0, n, step)]
        self._attempts = [0] * len(self._chunks)
        self.stats["calls"] += 1
        self.stats["chunks"] += len(self._chunks)
        if not cluster_alive(ray):  # before ray.put: see cluster_alive (~1 ms a generation)
            raise ClusterLost("ray: the cluster is gone (this driver's node is not alive)")
        try:
            gref = ray.put(genomes)
        except Exception as e:  # noqa: BLE001 - the object store (so the cluster) is unreachable
            raise ClusterLost(f"ray: cannot reach the cluster ({type(e).__name__}: {e})") from e
        pending: deque = deque(range(len(self._chunks)))
        by_ref: dict[Any, _Actor] = {}
        remaining = len(self._chunks)
        no_actor_since: float | None = None
        while remaining:
            self._collect_ready(0)
            now = time.monotonic()
            for actor in [a for a in self._actors if a.ready]:
                while pending and len(actor.inflight) < _DEPTH:
                    ci = pending.popleft()
                    a, b = self._chunks[ci]
                    ref = actor.handle.evaluate.remote(gref, a, b, seeds[a:b], descriptors)
                    if not actor.inflight:
                        actor.head_since = now
                    actor.inflight.append((ref, ci))
                    by_ref[ref] = actor
            if not by_ref:  # nothing running: wait for an actor to start, within the timeout
                no_actor_since = no_actor_since or now
                limit = self.timeout_s if self._started else max(self.timeout_s, START_GRACE_S)
                if now - no_actor_since > limit:
                    what = "evaluation.task_timeout_s" if self._started else "the first start"
                    raise ClusterLost(
                        f"ray: no worker could be started in {limit:g} s ({what}); is the "
                        "cluster up, with free CPUs?"
                    )
                self._collect_ready(_POLL_S)
                continue
            no_actor_since = None
            done, _ = ray.wait(list(by_ref), num_returns=1, timeout=_POLL_S)
            for ref in done:
                actor = by_ref.pop(ref, None)
                if actor is None or actor not in self._actors:
                    continue  # a chunk of an actor already given up on (requeued)
                ci = next(c for r, c in actor.inflight if r == ref)
                try:
                    value = ray.get(ref)
                except ray.exceptions.RayActorError:
                    self._drop_refs(actor, by_ref)
                    self._lose(actor, pending)
                    continue
                except ray.exceptions.RayTaskError as e:  # the problem itself raised
                    raise e.as_instanceof_cause() from None
                except ray.exceptions.ObjectLostError as e:  # the genomes' store is gone
                    raise ClusterLost(f"ray: the cluster lost this generation's data ({e})") from e
                a, b = self._chunks[ci]
                out[a:b] = np.asarray(value, dtype=np.float64).reshape(b - a, -1)
                remaining -= 1
                actor.inflight.remove((ref, ci))
                actor.head_since = time.monotonic()
            now = time.monotonic()
            for actor in [a for a in self._actors if a.inflight]:
                if now - actor.head_since > self.timeout_s:  # hung: kill it, retry elsewhere
                    self._drop_refs(actor, by_ref)
                    self._lose(actor, pending)
        return split_columns(out, K, descriptors)

    @staticmethod
    def _drop_refs(actor: _Actor, by_ref: dict[Any, _Actor]) -> None:
        for ref, _ci in actor.inflight:
            by_ref.pop(ref, None)

    def close(self) -> None:
        """Stop our actors; shut Ray down only if we started it (never a cluster)."""
        if self._closed:
            return
        self._closed = True
        for actor in self._actors:
            try:
                self.ray.kill(actor.handle, no_restart=True)
            except Exception:  # noqa: BLE001 - a dead cluster: nothing left to stop
                pass
        self._actors.clear()
        if self._owns_ray:
            try:
                self.ray.shutdown()
            except Exception:  # noqa: BLE001
                pass
