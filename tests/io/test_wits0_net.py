"""WITS0 over real loopback sockets: the client reconnects after the server is stopped and
restarted on the same port and records the gap; the server survives clients that leave, politely
or with a reset; lines split across TCP segments decode; a silent feed counts as cut.
Every scenario runs under asyncio.wait_for, so a hang fails the test instead of blocking it."""

import asyncio
import socket
import struct
import time

import pytest

from drilltwin.io.channels import Frame
from drilltwin.io.wits0 import encode_frame
from drilltwin.io.wits0_net import Wits0Client, Wits0Server

T0 = 1_695_631_044                               # 2023-09-25 08:37:24 UTC


def frame_text(k: int) -> str:
    return encode_frame(Frame(float(T0 + k), {"bit_depth": 1000.0 + k}))


async def until(condition, timeout_s: float = 5.0) -> None:
    """Wait for condition() to hold, polling; TimeoutError after timeout_s."""
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError("condition not met in time")
        await asyncio.sleep(0.01)


def run(scenario, timeout_s: float = 20.0):
    asyncio.run(asyncio.wait_for(scenario(), timeout_s))


def fast_client(port: int, **kw) -> Wits0Client:
    kw = {"backoff_initial_s": 0.05, "backoff_max_s": 0.2, "connect_timeout_s": 1.0, "idle_timeout_s": 5.0} | kw
    return Wits0Client("127.0.0.1", port, **kw)


def test_client_reconnects_after_server_restart_and_records_the_gap():
    async def scenario():
        server = Wits0Server()
        port = await server.start()
        client = fast_client(port)
        got = []

        async def consume():
            async for frame in client.frames():
                got.append(frame)

        task = asyncio.create_task(consume())
        await until(lambda: server.client_count == 1)
        server.broadcast(frame_text(0))
        await until(lambda: len(got) == 1)

        before_stop = time.time()
        await server.stop()
        await until(lambda: client.gaps)
        await asyncio.sleep(0.4)                  # the feed stays down; the client keeps trying
        assert client.failed_attempts >= 2 and not client.connected
        assert client.gaps[0].restored_at is None and client.gaps[0].reason == "closed"

        server = Wits0Server(port=port)           # same port
        assert await server.start() == port
        await until(lambda: server.client_count == 1)
        restarted = time.time()
        server.broadcast(frame_text(1))
        await until(lambda: len(got) == 2)

        gap = client.gaps[0]
        assert before_stop <= gap.lost_at < gap.restored_at <= restarted + 0.1
        assert gap.duration_s >= 0.4
        assert [f.values["bit_depth"] for f in got] == [1000.0, 1001.0]
        assert [f.time_s for f in got] == [T0, T0 + 1]
        assert client.connections == 2 and len(client.gaps) == 1
        client.stop()
        await asyncio.wait_for(task, 5)
        await server.stop()
        assert client.report.frames == 2 and client.report.unaccounted() == (0, 0)

    run(scenario)


def test_server_survives_clients_that_leave():
    async def scenario():
        async with Wits0Server() as server:
            polite = await asyncio.open_connection("127.0.0.1", server.port)
            rude = await asyncio.open_connection("127.0.0.1", server.port)
            stays = await asyncio.open_connection("127.0.0.1", server.port)
            await until(lambda: server.client_count == 3)

            polite[1].close()                     # FIN
            sock = rude[1].get_extra_info("socket")
            sock.setsockopt(socket.SOL_SOCKET, socket.SO_LINGER, struct.pack("ii", 1, 0))
            rude[1].transport.abort()             # RST
            await until(lambda: server.client_count == 1)
            for k in range(3):                    # writes to the gone clients must not break it
                server.broadcast(frame_text(k))
            data = b""
            while data.count(b"!!") < 3:
                data += await asyncio.wait_for(stays[0].read(65536), 5)
            assert data.decode().count("&&") == 3
            assert server.clients_served == 3 and server.client_count == 1
            stays[1].close()
            await until(lambda: server.client_count == 0)

    run(scenario)


def test_a_client_that_falls_behind_is_disconnected_not_skipped():
    async def scenario():
        async with Wits0Server(max_queue=2) as server:
            reader, writer = await asyncio.open_connection("127.0.0.1", server.port)
            await until(lambda: server.client_count == 1)
            sent = [server.broadcast(frame_text(k)) for k in range(4)]   # no await: its queue fills
            assert sent == [1, 1, 0, 0] and server.slow_disconnects == 1 and server.client_count == 0
            data = await asyncio.wait_for(reader.read(), 5)               # then EOF
            assert data.count(b"&&") == data.count(b"!!") <= 2             # whole frames or none
            writer.close()

    run(scenario)


def test_lines_split_across_tcp_segments():
    async def scenario():
        async with Wits0Server() as server:
            client = fast_client(server.port)
            got = []

            async def consume():
                async for frame in client.frames():
                    got.append(frame)

            task = asyncio.create_task(consume())
            await until(lambda: server.client_count == 1)
            text = frame_text(0) + frame_text(1)
            for i in range(0, len(text), 3):      # 3-byte segments
                server.broadcast(text[i:i + 3])
                await asyncio.sleep(0.002)
            await until(lambda: len(got) == 2)
            assert [f.values for f in got] == [{"bit_depth": 1000.0}, {"bit_depth": 1001.0}]
            client.stop()
            await asyncio.wait_for(task, 5)

    run(scenario)


def test_silent_feed_counts_as_a_gap_and_the_client_reconnects():
    async def scenario():
        async with Wits0Server() as server:
            client = fast_client(server.port, idle_timeout_s=0.2)
            task = asyncio.create_task(anext(client.frames(), None))
            await until(lambda: client.gaps and client.gaps[0].restored_at is not None)
            assert client.gaps[0].reason == "no data for 0.2 s" and client.connections >= 2
            client.stop()
            await asyncio.wait_for(task, 5)

    run(scenario)


def test_client_stops_while_the_server_is_down():
    async def scenario():
        with socket.socket() as s:                # a free port with nobody listening
            s.bind(("127.0.0.1", 0))
            port = s.getsockname()[1]
        client = fast_client(port)
        task = asyncio.create_task(anext(client.frames(), None))
        await until(lambda: client.failed_attempts >= 3)
        client.stop()
        assert await asyncio.wait_for(task, 5) is None
        assert client.connections == 0 and len(client.gaps) == 1          # down from the start: one gap
        assert client.gaps[0].restored_at is None and client.gaps[0].reason.startswith("cannot connect (")

    run(scenario)


@pytest.mark.parametrize("kwargs, message", [
    ({"port": 0}, r"port = 0: expected 1-65535"),
    ({"backoff_initial_s": 0}, r"backoff_initial_s = 0: expected a number of seconds > 0"),
    ({"backoff_factor": 0.5}, r"backoff_factor = 0.5: expected >= 1"),
    ({"idle_timeout_s": -1}, r"idle_timeout_s = -1: expected a number of seconds > 0"),
])
def test_client_refuses_bad_settings(kwargs, message):
    kwargs = {"port": 1} | kwargs
    with pytest.raises(ValueError, match=message):
        Wits0Client("127.0.0.1", **kwargs)
