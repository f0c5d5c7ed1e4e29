"""A dask.distributed client that fails fast: a scheduler that does not answer, or one with no
worker, is refused in seconds with how to start them, never waited on."""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager

CONNECT_TIMEOUT_S = 5.0
WORKER_TIMEOUT_S = 10.0


def how_to_start(address: str) -> str:
    """The two commands that bring up a cluster at `address` ('tcp://host:port')."""
    port = address.rsplit(":", 1)[-1] if address.count(":") >= 2 else "8786"
    return f"start one with `dask scheduler --port {port}` and a worker with `dask worker {address}`"


@contextmanager
def dask_client(address: str, *, connect_timeout_s: float = CONNECT_TIMEOUT_S,
                worker_timeout_s: float = WORKER_TIMEOUT_S) -> Iterator:
    """A dask Client on the scheduler at `address` with at least one worker; ConnectionError
    (one line, with how to start them) when no scheduler answers within connect_timeout_s [s]
    or no worker has joined within worker_timeout_s [s]; ValueError for a malformed address."""
    from dask.distributed import Client

    try:
        client = Client(address, timeout=f"{connect_timeout_s}s")
    except (OSError, TimeoutError):
        raise ConnectionError(f"dask scheduler {address}: no answer within {connect_timeout_s:g} s; "
                              f"{how_to_start(address)}") from None
    except (ValueError, TypeError) as exc:
        raise ValueError(f"dask scheduler {address!r}: not an address like tcp://host:8786 ({exc})") from None
    try:
        try:
            client.wait_for_workers(1, timeout=worker_timeout_s)
        except TimeoutError:
            raise ConnectionError(f"dask scheduler {address}: no worker joined within {worker_timeout_s:g} s; "
                                  f"start one with `dask worker {address}`") from None
        yield client
    finally:
        client.close()
