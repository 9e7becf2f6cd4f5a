"""Work on a Dask cluster: ``--dask local:N`` starts a local cluster of N worker processes on 127.0.0.1,
``--scheduler ADDRESS`` joins an existing one, and in Python a ``dask.distributed.Client`` can be passed.
Chunks of rows are the unit of work; a chunk whose worker is lost is computed again (dask retries it);
the chunks come back in order, so a result is the same, bit for bit, as in one process (every row is
solved on its own)."""

from __future__ import annotations

import contextlib

from .errors import InputError

__all__ = ["cluster_client", "map_chunks"]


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
    from dask.distributed import Client, LocalCluster

    if dask is not None:
        kind, _, count = str(dask).partition(":")
        if kind != "local" or not count.isdigit() or not 1 <= int(count) <= 256:
            raise InputError(f"--dask {dask!r}: give local:N with N workers in [1, 256], e.g. local:2")
        cluster = LocalCluster(n_workers=int(count), threads_per_worker=1, host="127.0.0.1", dashboard_address=None,
                               processes=True, silence_logs=40)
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
    chunk whose worker dies is run again, up to ``retries`` times)."""
    if client is None:
        return [fn(ch) for ch in chunks]
    data = client.scatter(list(chunks))            # the chunks go to the workers once, not in the task graph
    futures = client.map(fn, data, pure=False, retries=retries)
    return client.gather(futures)
