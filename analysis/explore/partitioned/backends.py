"""Where partition workers run: in this process or in spawned processes.

A :class:`Backend` starts one :class:`PartitionWorker` per partition and calls their methods
in lock step; :class:`InlineBackend` keeps them here, :class:`ProcessBackend` in spawned
processes (the Ray backend is :mod:`.ray_backend`; the registry of names is in :mod:`.run`)."""

from __future__ import annotations

import os
import traceback
from collections.abc import Sequence
from typing import Any


from .spec import ModelSpec, PartitionError
from .worker import make_worker

__all__ = ['Backend', 'InlineBackend', 'ProcessBackend', 'PartitionHost']


class Backend:
    """Runs one :class:`PartitionWorker` per partition and calls them in rounds.

    Subclasses implement :meth:`start`, :meth:`call` and :meth:`close`;
    :meth:`exchange` relays the out-boxes through the coordinator unless a
    backend can move them between workers directly (Ray does; so do compiled
    workers of the :class:`ProcessBackend`, through shared memory).
    """

    name = "backend"
    partitions = 0

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool, explorer: str = "python") -> None:
        """Start one worker per partition (*explorer*: ``"python"`` or ``"compiled"``, see :func:`make_worker`)."""
        raise NotImplementedError

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        """Call *method* on every partition at once (``args[i]`` for partition *i*); the results in order."""
        raise NotImplementedError

    def exchange(self) -> list[int]:
        """Route every out-box to its owner; the owners' counts of new states."""
        return self._route(self.call("take_outboxes"))

    def _route(self, boxes: list) -> list[int]:
        """Hand partition *j* the batches ``boxes[i][j]`` of every partition *i*; the counts of new states."""
        P = self.partitions
        return self.call("receive", [tuple(boxes[i][j] for i in range(P)) for j in range(P)])

    def finish(self) -> None:
        """The exploration is over and the workers stay (the caller's backend): release
        what only an exploration needs."""

    def close(self) -> None:
        pass

    def __enter__(self) -> Backend:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


class InlineBackend(Backend):
    """All partitions in this process, called one after the other (tests, debugging)."""

    name = "inline"

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool, explorer: str = "python") -> None:
        self.partitions = partitions
        self.workers = [make_worker(spec, i, partitions, keep, condense, explorer) for i in range(partitions)]

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        return [getattr(w, method)(*(args[i] if args else ())) for i, w in enumerate(self.workers)]

    def exchange(self) -> list[int]:
        return self._route(self.call("take_outboxes", [(False,)] * self.partitions))  # same process: no need to encode


class PartitionHost:
    """A long-lived holder of one :class:`PartitionWorker` (a process or an actor).

    Backends keep hosts between explorations and :meth:`setup` a new worker
    for each, so worker start-up (imports, connecting) is paid once.
    """

    def __init__(self) -> None:
        self.worker: Any = None

    def setup(self, spec: ModelSpec, index: int, partitions: int, keep: str, condense: bool,
              explorer: str = "python") -> int:
        self.clear()
        self.worker = make_worker(spec, index, partitions, keep, condense, explorer)
        return os.getpid()

    def clear(self) -> int:
        """Drop the worker (an idle host of a pool), releasing what it holds (shared segments)."""
        release = getattr(self.worker, "release", None)
        self.worker = None
        if release is not None:
            release()
        return os.getpid()

    def run(self, method: str, *args: Any) -> Any:
        if self.worker is None:
            raise PartitionError("no partition worker here: call setup() first")
        return getattr(self.worker, method)(*args)


def _process_main(conn: Any) -> None:
    """The loop of one partition process: receive ``(kind, method, args)``, send ``(ok, result)``."""
    host = PartitionHost()
    while True:
        try:
            msg = conn.recv()
        except (EOFError, OSError, KeyboardInterrupt):
            return
        if msg is None:
            host.clear()
            return
        kind, method, args = msg
        try:
            if kind == "setup":
                result = host.setup(*args)
            elif kind == "clear":
                result = host.clear()
            else:
                result = host.run(method, *args)
            conn.send((True, result))
        except KeyboardInterrupt:
            return
        except BaseException as e:  # noqa: BLE001 -- reported to the coordinator as a PartitionError
            conn.send((False, _error_text(e)))


def _error_text(e: BaseException) -> str:
    return "".join(traceback.format_exception(type(e), e, e.__traceback__)).rstrip()


class ProcessBackend(Backend):
    """One spawned process per partition (multiprocessing, ``spawn`` start method).

    Each process rebuilds the net from the :class:`ModelSpec`.  Compiled
    workers put their batches of packed rows in shared-memory segments and the
    coordinator passes on only the segments' names (:mod:`.shared_boxes`; a
    batch the shared memory has no room for goes through the pipes); Python
    workers' batches of encoded states are pickled through pipes via the
    coordinator.  A ProcessBackend
    passed to :func:`partitioned_state_space` keeps its processes for the next
    exploration (use it as a context manager, or call :meth:`close`).
    Scripts that use it need the usual ``if __name__ == "__main__":`` guard.
    """

    name = "processes"

    def __init__(self, start_timeout: float = 300.0) -> None:
        self.start_timeout = start_timeout
        self.procs: list[Any] = []
        self.conns: list[Any] = []
        self.explorer = "python"

    def start(self, spec: ModelSpec, partitions: int, keep: str, condense: bool, explorer: str = "python") -> None:
        import multiprocessing as mp

        if not all(p.is_alive() for p in self.procs):
            self.close()
        ctx = mp.get_context("spawn")
        while len(self.procs) < partitions:  # the pool grows as needed; extra processes idle
            parent, child = ctx.Pipe()
            p = ctx.Process(target=_process_main, args=(child,), name=f"cpn-partition-{len(self.procs)}",
                            daemon=True)
            p.start()
            child.close()
            self.procs.append(p)
            self.conns.append(parent)
        self.partitions = partitions
        self.explorer = explorer
        for i, c in enumerate(self.conns):
            c.send(("setup", None, (spec, i, partitions, keep, condense, explorer)) if i < partitions
                   else ("clear", None, ()))
        for i, c in enumerate(self.conns):
            if not c.poll(self.start_timeout):
                self.close()
                raise PartitionError(f"partition {i}: worker process did not start within {self.start_timeout} s")
            self._result(i, c)

    def _result(self, i: int, conn: Any) -> Any:
        try:
            ok, value = conn.recv()
        except (EOFError, OSError):
            p = self.procs[i]
            p.join(1)
            raise PartitionError(f"partition {i}: worker process died (exit code {p.exitcode})") from None
        if not ok:
            raise PartitionError(f"partition {i} failed:\n{value}")
        return value

    def call(self, method: str, args: Sequence[tuple] | None = None) -> list:
        conns = self.conns[:self.partitions]
        for i, c in enumerate(conns):
            c.send(("run", method, args[i] if args else ()))
        return [self._result(i, c) for i, c in enumerate(conns)]

    def exchange(self) -> list[int]:
        """Route every out-box to its owner: compiled partitions pass packed rows
        through shared memory (:mod:`.shared_boxes`), the coordinator only their
        references; Python partitions send encoded states through the pipes."""
        if self.explorer != "compiled":
            return super().exchange()
        return self._route(self.call("take_outboxes", [(True, True)] * self.partitions))

    def finish(self) -> None:
        """Unlink the compiled workers' shared segments: an idle pool holds none (a pool
        never closed would otherwise leave them to the resource tracker at exit)."""
        if self.explorer == "compiled":
            self.call("release")

    def close(self) -> None:
        for c in self.conns:
            try:
                c.send(None)
            except OSError:
                pass
        for p in self.procs:
            p.join(5)
            if p.is_alive():
                p.terminate()
                p.join(5)
        for c in self.conns:
            c.close()
        self.procs, self.conns = [], []

