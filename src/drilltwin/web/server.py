"""The dashboard's HTTP server: uvicorn in the caller's event loop, on a loopback socket bound
at construction (so that a taken port is a clear error at once); signals are left to the caller.

Every client of a loopback socket is on 127.0.0.1, so X-Forwarded-For and X-Forwarded-Proto are
not trusted (uvicorn trusts them from loopback by default): a client would choose the address
that log-in rate limits and the audit log count. Websocket messages are capped at WS_MAX_BYTES."""

from __future__ import annotations

import asyncio
import contextlib
import socket

WS_MAX_BYTES = 2 ** 20
"""Largest websocket message accepted [bytes]: the page sends one hello of a few hundred."""


class WebServer:
    """Serve the ASGI `app` on 127.0.0.1:port (0: a free one); url once bound."""

    def __init__(self, app, port: int):
        import uvicorn

        class Server(uvicorn.Server):
            @contextlib.contextmanager
            def capture_signals(self):
                yield

        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            self.sock.bind(("127.0.0.1", port))
        except OSError as exc:
            self.sock.close()
            raise ValueError(f"port = {port}: cannot listen on 127.0.0.1:{port} ({exc.strerror}); choose another "
                             "port (0: a free one)") from exc
        self.url = f"http://127.0.0.1:{self.sock.getsockname()[1]}"
        self.server = Server(uvicorn.Config(app, log_level="warning", lifespan="off", timeout_graceful_shutdown=2,
                                            proxy_headers=False, ws_max_size=WS_MAX_BYTES, server_header=False))
        self.task: asyncio.Task | None = None

    async def start(self) -> str:
        self.task = asyncio.get_running_loop().create_task(self.server.serve(sockets=[self.sock]))
        for _ in range(200):
            if self.server.started or self.task.done():
                break
            await asyncio.sleep(0.05)
        if not self.server.started:
            raise RuntimeError(f"the dashboard did not start on {self.url}")
        return self.url

    async def stop(self) -> None:
        if self.task is not None:
            self.server.should_exit = True
            with contextlib.suppress(Exception):
                await asyncio.wait_for(self.task, 5.0)
        self.sock.close()
