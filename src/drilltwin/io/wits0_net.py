"""WITS0 over TCP (asyncio): a client that reconnects with exponential backoff and records every
gap in the feed, and a server that streams WITS0 text to any number of clients.

The client's `frames()` is an async iterator of decoded Frames that survives the feed being cut:
a closed or reset connection, or no data for `idle_timeout_s`, opens a `Gap` (when it was cut);
so does the first attempt if it fails (a feed down, or not there, from the start); the next
successful connection closes it (when it came back). All waits are bounded.
"""

from __future__ import annotations

import asyncio
import contextlib
import logging
import time
from collections.abc import AsyncIterator, Callable
from dataclasses import dataclass

from drilltwin.io.channels import Frame
from drilltwin.io.wits0 import ChannelMap, ParseReport, Wits0Decoder

__all__ = ["Gap", "Wits0Client", "Wits0Server"]

log = logging.getLogger(__name__)


@dataclass
class Gap:
    """A cut in the feed: when the connection was lost and when the next one was made (UNIX s,
    UTC; restored_at is None while the feed is still down), and why it was cut."""

    lost_at: float
    reason: str
    restored_at: float | None = None

    @property
    def duration_s(self) -> float | None:
        """How long the feed was down [s], None while it still is."""
        return None if self.restored_at is None else self.restored_at - self.lost_at


def _positive(name: str, value: float) -> float:
    if not value > 0:
        raise ValueError(f"{name} = {value!r}: expected a number of seconds > 0")
    return float(value)


class Wits0Client:
    """Reads a WITS0 feed from host:port and decodes it, reconnecting after any loss.

    Retries wait backoff_initial_s, then backoff_factor times longer each failure, at most
    backoff_max_s; the first retry after a lost connection is immediate. A connection that
    delivers nothing for idle_timeout_s (None: wait forever) counts as lost, and a feed that cannot
    be reached at the start is a gap from the first attempt on. Frames without date/
    time items get the arrival time (wall_clock). One decoder and its report span all connections.
    """

    def __init__(self, host: str, port: int, channel_map: ChannelMap | None = None, *,
                 backoff_initial_s: float = 0.5, backoff_max_s: float = 30.0, backoff_factor: float = 2.0,
                 connect_timeout_s: float = 5.0, idle_timeout_s: float | None = 60.0,
                 read_bytes: int = 65536, wall_clock: Callable[[], float] = time.time):
        if not 0 < port < 65536:
            raise ValueError(f"port = {port!r}: expected 1-65535")
        self.host, self.port = host, port
        self.backoff_initial_s = _positive("backoff_initial_s", backoff_initial_s)
        self.backoff_max_s = _positive("backoff_max_s", backoff_max_s)
        if not backoff_factor >= 1:
            raise ValueError(f"backoff_factor = {backoff_factor!r}: expected >= 1")
        self.backoff_factor = float(backoff_factor)
        self.connect_timeout_s = _positive("connect_timeout_s", connect_timeout_s)
        self.idle_timeout_s = None if idle_timeout_s is None else _positive("idle_timeout_s", idle_timeout_s)
        if read_bytes < 1:
            raise ValueError(f"read_bytes = {read_bytes!r}: expected >= 1")
        self.read_bytes, self.wall_clock = read_bytes, wall_clock
        self.decoder = Wits0Decoder(channel_map, clock=wall_clock, source=f"wits0://{host}:{port}")
        self.gaps: list[Gap] = []
        self.connections = 0          # successful connections
        self.failed_attempts = 0      # connection attempts refused or timed out
        self.connected = False
        self._stopping = False
        self._wake: asyncio.Event | None = None
        self._writer: asyncio.StreamWriter | None = None

    @property
    def report(self) -> ParseReport:
        """The decoder's parse report over every connection so far."""
        return self.decoder.report

    def stop(self) -> None:
        """Make frames() end: close the connection, or stop waiting for the next attempt."""
        self._stopping = True
        if self._wake is not None:
            self._wake.set()
        if self._writer is not None:
            self._writer.close()

    async def _pause(self, seconds: float) -> None:
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(self._wake.wait(), seconds)

    async def _connect(self) -> tuple[asyncio.StreamReader, asyncio.StreamWriter] | None:
        try:
            return await asyncio.wait_for(asyncio.open_connection(self.host, self.port), self.connect_timeout_s)
        except (OSError, TimeoutError) as exc:
            self.failed_attempts += 1
            log.debug("wits0 client: connecting to %s:%s failed (%r)", self.host, self.port, exc)
            if self.connections == 0 and not self.gaps:      # down from the start: that is a gap too
                why = (f"no answer within {self.connect_timeout_s:g} s" if isinstance(exc, TimeoutError)
                       else f"{type(exc).__name__}: {exc}")
                self.gaps.append(Gap(self.wall_clock(), f"cannot connect ({why})"))
                log.warning("wits0 feed %s:%s unreachable (%s); retrying", self.host, self.port, why)
            return None

    async def frames(self) -> AsyncIterator[Frame]:
        """Decoded frames, for as long as the client runs (until stop())."""
        self._wake = asyncio.Event()
        delay = 0.0
        while not self._stopping:
            if delay:
                await self._pause(delay)
                if self._stopping:
                    break
            conn = await self._connect()
            if conn is None:
                delay = min(max(delay * self.backoff_factor, self.backoff_initial_s), self.backoff_max_s)
                continue
            reader, self._writer = conn
            self.connections += 1
            self.connected, delay = True, 0.0
            if self.gaps and self.gaps[-1].restored_at is None:
                gap = self.gaps[-1]
                gap.restored_at = self.wall_clock()
                log.warning("wits0 feed %s:%s back after %.1f s", self.host, self.port, gap.duration_s)
            try:
                reason = ""
                while not reason:
                    try:
                        data = await asyncio.wait_for(reader.read(self.read_bytes), self.idle_timeout_s)
                    except TimeoutError:
                        reason = f"no data for {self.idle_timeout_s:g} s"
                        continue
                    except OSError as exc:
                        reason = f"connection error {exc!r}"
                        continue
                    if not data:
                        reason = "closed"
                        continue
                    for frame in self.decoder.feed(data):
                        yield frame
            finally:
                self.connected = False
                self._writer.close()
                with contextlib.suppress(OSError, TimeoutError):
                    await asyncio.wait_for(self._writer.wait_closed(), 1.0)
                self._writer = None
            for frame in self.decoder.end_stream():
                yield frame
            if not self._stopping:
                self.gaps.append(Gap(self.wall_clock(), reason))
                log.warning("wits0 feed %s:%s cut (%s); reconnecting", self.host, self.port, reason)


class Wits0Server:
    """Streams WITS0 text to every connected client. Binds to loopback and an ephemeral port by
    default; a client whose queue of unsent messages fills up (max_queue) is disconnected rather
    than silently skipped. Incoming data from clients is read and ignored."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, *, max_queue: int = 1000):
        if not 0 <= port < 65536:
            raise ValueError(f"port = {port!r}: expected 0 (ephemeral) or 1-65535")
        if max_queue < 1:
            raise ValueError(f"max_queue = {max_queue!r}: expected >= 1")
        self.host, self.port, self.max_queue = host, port, max_queue
        self.clients_served = 0
        self.slow_disconnects = 0
        self._server: asyncio.base_events.Server | None = None
        self._queues: dict[asyncio.Task, asyncio.Queue] = {}     # clients being served
        self._handlers: set[asyncio.Task] = set()                 # their tasks, until they end

    @property
    def client_count(self) -> int:
        """Clients connected now."""
        return len(self._queues)

    async def start(self) -> int:
        """Start listening; returns the port (the ephemeral one chosen when port was 0)."""
        self._server = await asyncio.start_server(self._serve, self.host, self.port)
        self.port = self._server.sockets[0].getsockname()[1]
        return self.port

    async def __aenter__(self) -> Wits0Server:
        await self.start()
        return self

    async def __aexit__(self, *exc) -> None:
        await self.stop()

    def broadcast(self, text: str | bytes) -> int:
        """Queue text (e.g. an encode_frame result) for every client; returns how many got it."""
        data = text.encode("latin-1") if isinstance(text, str) else bytes(text)
        sent = 0
        for task, queue in list(self._queues.items()):
            try:
                queue.put_nowait(data)
                sent += 1
            except asyncio.QueueFull:
                self.slow_disconnects += 1
                log.warning("wits0 server: client too slow (%d messages queued); disconnecting", self.max_queue)
                del self._queues[task]
                task.cancel()
        return sent

    async def _serve(self, reader: asyncio.StreamReader, writer: asyncio.StreamWriter) -> None:
        task = asyncio.current_task()
        queue: asyncio.Queue = asyncio.Queue(self.max_queue)
        self._queues[task] = queue
        self._handlers.add(task)
        task.add_done_callback(self._handlers.discard)
        self.clients_served += 1

        async def drain_incoming() -> None:
            while await reader.read(4096):
                pass

        async def send() -> None:
            while True:
                writer.write(await queue.get())
                await writer.drain()

        jobs = [asyncio.ensure_future(drain_incoming()), asyncio.ensure_future(send())]
        try:
            await asyncio.wait(jobs, return_when=asyncio.FIRST_COMPLETED)
        except asyncio.CancelledError:
            pass
        finally:
            for job in jobs:
                job.cancel()
            for job in jobs:
                with contextlib.suppress(asyncio.CancelledError, OSError):
                    await job
            self._queues.pop(task, None)
            writer.close()
            with contextlib.suppress(OSError, TimeoutError, asyncio.CancelledError):
                await asyncio.wait_for(writer.wait_closed(), 1.0)

    async def stop(self) -> None:
        """Stop listening and close every client connection."""
        server, self._server = self._server, None
        if server is not None:
            server.close()
        tasks = [t for t in self._handlers if not t.done()]
        for task in tasks:
            task.cancel()
        if tasks:
            await asyncio.wait(tasks, timeout=5.0)
        if server is not None:
            await asyncio.wait_for(server.wait_closed(), 5.0)
