"""Servers that are not Dask schedulers, for the ``--scheduler`` bad-input tests: one that
accepts and never answers, one that answers HTTP, one that sends garbage."""
from __future__ import annotations

import contextlib
import socket
import threading


@contextlib.contextmanager
def fake_server(kind: str):
    """``tcp://127.0.0.1:PORT`` of a server of ``kind``: ``silent``, ``http`` or ``garbage``."""
    srv = socket.socket()
    srv.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
    srv.bind(("127.0.0.1", 0))
    srv.listen(16)
    srv.settimeout(0.2)
    stop = threading.Event()
    conns: list[socket.socket] = []

    def serve() -> None:
        while not stop.is_set():
            try:
                c, _ = srv.accept()
            except (TimeoutError, OSError):
                continue
            conns.append(c)
            with contextlib.suppress(OSError):
                if kind == "http":
                    c.settimeout(1.0)
                    with contextlib.suppress(OSError):
                        c.recv(65536)
                    c.sendall(b"HTTP/1.1 400 Bad Request\r\nContent-Length: 11\r\nConnection: close\r\n\r\nbad request")
                    c.close()
                elif kind == "garbage":
                    c.sendall(bytes(range(256)) * 8)
                    c.close()
    t = threading.Thread(target=serve, daemon=True)
    t.start()
    try:
        yield f"tcp://127.0.0.1:{srv.getsockname()[1]}"
    finally:
        stop.set()
        t.join(2)
        for c in conns:
            with contextlib.suppress(OSError):
                c.close()
        srv.close()
