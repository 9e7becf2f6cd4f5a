"""Work on a Dask cluster: ``--dask local:N`` starts a local cluster of N worker processes on 127.0.0.1,
``--scheduler ADDRESS`` joins an existing one, and in Python a ``dask.distributed.Client`` can be passed.
Chunks (of rows, samples or grid points) are the unit of work. :func:`map_chunks` scatters them and
gathers their results in order (a batch, Monte Carlo); :func:`stream_chunks` hands them out a few at a
time and yields each result as it is finished (a sweep, which stores each one in its checkpoint). A
chunk whose worker is lost is computed again on another. Every row is solved on its own, so a result is
the same, bit for bit, as in one process. See docs/cluster.md."""

from __future__ import annotations

import contextlib

from .errors import InputError

__all__ = ["cluster_client", "check_client", "map_chunks", "stream_chunks", "solve_rows", "workers_of", "piece_edges"]


@contextlib.contextmanager
def cluster_client(dask=None, scheduler=None, client=None):
    """A ``dask.distributed.Client`` for ``dask`` ("local:N"), ``scheduler`` (an address) or ``client``
    (yielded as is), closed afterwards if made here; None if none is asked for."""
    given = [x for x in (dask, scheduler, client) if x is not None]
    if len(given) > 1:
        raise InputError("give one of --dask local:N, --scheduler ADDRESS (or a client), not several")
    if client is not None or not given:
        yield client
        return
    # BLAS reads its thread count when it is first loaded, and dask sets OMP/MKL/OPENBLAS_NUM_THREADS=1 in
    # this process for its workers: load it first, so that this process's own linear algebra (the
    # optimizer's SLSQP) runs as it does without a cluster, to the bit
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from dask.distributed import Client, LocalCluster

    if dask is not None:
        kind, _, count = str(dask).partition(":")
        if kind != "local" or not count.isdigit() or not 1 <= int(count) <= 256:
            raise InputError(f"--dask {dask!r}: give local:N with N workers in [1, 256], e.g. local:2")
        # the scheduler's HTTP server on a free port of 127.0.0.1 (not 8787, which another may hold)
        cluster = LocalCluster(n_workers=int(count), threads_per_worker=1, host="127.0.0.1",
                               dashboard_address="127.0.0.1:0", processes=True, silence_logs=40)
        c = Client(cluster)
        try:
            yield c
        finally:
            c.close()
            cluster.close()
        return
    try:
        c = Client(str(scheduler), timeout=10)
    except (OSError, TimeoutError) as exc:
        raise InputError(f"--scheduler {scheduler!r}: no Dask scheduler answers there ({exc})") from None
    try:
        yield c
    finally:
        c.close()


def map_chunks(fn, chunks, client=None, retries=3):
    """``[fn(chunk) for chunk in chunks]``, on the cluster's workers if ``client`` is given (in order; a
    chunk whose worker is lost is sent again and run on another, and one that raises an unexpected error
    is tried again, up to ``retries`` times each; an error of :mod:`synchrosim.errors` is raised at once)."""
    if client is None:
        return [fn(ch) for ch in chunks]
    check_client(client)
    from concurrent.futures import CancelledError

    chunks = list(chunks)
    results = [None] * len(chunks)
    todo = list(range(len(chunks)))
    for _ in range(int(retries) + 1):
        # the chunks go to the workers once, not in the task graph; a chunk is kept only by the worker it
        # was sent to, so when that worker is lost the chunk is sent again (below) and solved elsewhere
        data = client.scatter([chunks[i] for i in todo], hash=False)
        futures = client.map(_guarded, [fn] * len(todo), data, pure=False, retries=retries)
        lost = []
        for i, fut in zip(todo, futures):
            try:
                r = fut.result()               # an error that outlived its retries is raised here
            except CancelledError:             # its data went with a lost worker
                lost.append(i)
                continue
            if isinstance(r, _Refused):        # a user mistake: raised here, not tried again
                raise r.error
            results[i] = r
        todo = lost
        if not todo:
            return results
    raise RuntimeError(f"{len(todo)} chunk(s) were lost with their workers {int(retries) + 1} times: is the "
                       f"cluster losing workers (memory, a batch system's time limit)?")


def check_client(client) -> None:
    """Refuse (InputError) a ``client`` that is not a ``dask.distributed.Client``."""
    if not all(callable(getattr(client, m, None)) for m in ("submit", "scatter", "map", "scheduler_info")):
        shown = repr(client) if isinstance(client, (str, int, float)) else type(client).__name__
        raise InputError(f"client = {shown}: give a dask.distributed.Client, e.g. "
                         f"synchrosim.cluster.cluster_client('local:2') or Client('tcp://host:8786'), or None")


def workers_of(client) -> int:
    """The number of workers ``client``'s cluster has now (at least 1: a cluster still starting its workers
    gets work when they come)."""
    try:
        return max(1, len(client.scheduler_info().get("workers", {})))
    except Exception:  # noqa: BLE001 - a scheduler that does not answer: plan for one worker
        return 1


def piece_edges(n, client, per_worker, pieces=None):
    """The row edges of ``n`` rows cut into ``pieces`` consecutive pieces (default ``per_worker`` per worker
    of ``client``'s cluster; never more pieces than rows): an int array from 0 to n."""
    import numpy as np

    k = max(1, min(int(pieces) if pieces else per_worker * workers_of(client), int(n)))
    return np.linspace(0, int(n), k + 1).astype(int)


class _Refused:
    """A user mistake raised on a worker (an error of synchrosim.errors): sent back, not retried."""

    def __init__(self, error):
        self.error = error


def _guarded(fn, *args):
    from .errors import SynchrosimError

    try:
        return fn(*args)
    except SynchrosimError as e:         # the same on every try: no retry, raised where the work was asked for
        return _Refused(e)


_NOTHING = object()


def stream_chunks(fn, chunks, client=None, *, shared=_NOTHING, retries=3, ahead=None):
    """Yield ``(chunk, fn(chunk))`` (or ``fn(shared, chunk)``) as each chunk is finished.

    Without ``client`` in order, in this process. With it, on the cluster's workers, in the order the
    chunks finish: at most ``ahead`` chunks (default four per worker, plus two) are handed out at a time,
    so that a long iterator of chunks is made as the work goes and the finished chunks can be stored as
    they arrive. A chunk whose worker is lost is run again on another (the scheduler reschedules it;
    each chunk carries all it needs, so nothing is lost with the worker), and one that raises an
    unexpected error is tried again up to ``retries`` times. An error of :mod:`synchrosim.errors` (a user
    mistake, the same on every try) is raised here at once. Stopping the iteration (an error, Ctrl-C)
    cancels the chunks still out.
    """
    if client is None:
        for ch in chunks:
            yield ch, (fn(ch) if shared is _NOTHING else fn(shared, ch))
        return
    check_client(client)
    from dask.distributed import as_completed

    ahead = int(ahead) if ahead else 4 * workers_of(client) + 2
    chunks = iter(chunks)
    out = {}                             # future -> its chunk
    done = as_completed()

    def hand_out():
        for ch in chunks:
            args = (ch,) if shared is _NOTHING else (shared, ch)
            fut = client.submit(_guarded, fn, *args, pure=False, retries=retries)
            out[fut] = ch
            done.add(fut)
            if len(out) >= ahead:
                return

    try:
        hand_out()
        for fut in done:
            ch = out.pop(fut)
            result = fut.result()
            fut.release()
            if isinstance(result, _Refused):
                raise result.error
            yield ch, result
            hand_out()
    finally:
        if out:
            client.cancel(list(out))


def solve_rows(fn, cases, n, client, kwargs, pieces=None):
    """``fn(cases, **kwargs)`` (a batch solver returning one DataFrame row per case) on ``client``'s workers,
    in ``pieces`` pieces of consecutive rows (default four per worker); the frames joined in order.

    ``cases`` is a DataFrame or a mapping of arrays of ``n`` rows (a 0-d array is every row's value).
    Rows are solved on their own, so the frame is the one ``fn`` makes in one process, bit for bit."""
    import functools

    import numpy as np
    import pandas as pd

    edges = piece_edges(n, client, 4, pieces)
    if isinstance(cases, pd.DataFrame):
        parts = [cases.iloc[lo:hi] for lo, hi in zip(edges[:-1], edges[1:])]
    else:
        parts = [{c: (v if np.ndim(v) == 0 else v[lo:hi]) for c, v in cases.items()}
                 for lo, hi in zip(edges[:-1], edges[1:])]
    frames = map_chunks(functools.partial(fn, **kwargs), parts, client)
    return pd.concat(frames, ignore_index=True) if len(frames) > 1 else frames[0]
