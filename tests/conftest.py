"""Fixtures shared across the test folders."""

import asyncio
import threading

import pytest


class LoopThread:
    """An asyncio loop in a daemon thread; run() waits for a coroutine at most timeout_s."""

    def __init__(self):
        self.loop = asyncio.new_event_loop()
        self.thread = threading.Thread(target=self.loop.run_forever, daemon=True)
        self.thread.start()

    def run(self, coro, timeout_s=30.0):
        return asyncio.run_coroutine_threadsafe(coro, self.loop).result(timeout_s)

    def call(self, fn, *args):
        """fn(*args) inside the loop's thread (objects owned by the loop are only touched there)."""
        async def call():
            return fn(*args)
        return self.run(call())

    def close(self):
        self.loop.call_soon_threadsafe(self.loop.stop)
        self.thread.join(5.0)
        self.loop.close()


@pytest.fixture(scope="module")
def loop():
    """One event loop in a background thread per test module (servers and clients live there)."""
    lt = LoopThread()
    yield lt
    lt.close()


class Relay:
    """A loopback TCP relay to target_port; while `silent` it swallows every byte both ways
    and keeps every socket open (a link that has died without closing)."""

    def __init__(self, target_port):
        self.target_port, self.silent, self.refusing = target_port, False, False
        self._writers = []

    async def start(self):
        self._server = await asyncio.start_server(self._relay, "127.0.0.1", 0)
        self.port = self._server.sockets[0].getsockname()[1]

    def cut(self):
        """Close every relayed connection and refuse new ones until restore() (a cable pulled)."""
        self.refusing = True
        for w in self._writers:
            w.close()
        self._writers = []

    def restore(self):
        self.refusing = False

    async def _relay(self, reader, writer):
        if self.refusing:
            writer.close()
            return
        up_reader, up_writer = await asyncio.open_connection("127.0.0.1", self.target_port)
        self._writers += [writer, up_writer]
        await asyncio.gather(self._pipe(reader, up_writer), self._pipe(up_reader, writer), return_exceptions=True)
        writer.close()
        up_writer.close()

    async def _pipe(self, reader, writer):
        while data := await reader.read(65536):
            if not self.silent:
                writer.write(data)
                await writer.drain()

    async def stop(self):
        self._server.close()
        for w in self._writers:
            w.close()
        await self._server.wait_closed()


@pytest.fixture
def loopback_relay():
    """The Relay class: relay = loopback_relay(port); await relay.start(); relay.port; relay.silent = True."""
    return Relay
