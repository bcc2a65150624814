"""The viewer's web server: meshcat's scene bridge on exactly the host and port asked for."""

from __future__ import annotations

import asyncio
import contextlib
import errno
import json
import sys
import threading
import warnings

from ..errors import ParameterError, PortInUseError

DEFAULT_HOST = "127.0.0.1"
DEFAULT_PORT = 7000


def is_loopback(address: str) -> bool:
    """Whether ``address`` (as bound) is reachable from this machine only."""
    import ipaddress

    try:
        return ipaddress.ip_address(address.split("%")[0]).is_loopback
    except ValueError:
        return address == "localhost"


def _url_host(host: str) -> str:
    """The host as it goes in a URL: wildcards become loopback, IPv6 literals get brackets."""
    if host in ("", "0.0.0.0"):
        return "127.0.0.1"
    if host == "::":
        return "[::1]"
    return f"[{host}]" if ":" in host else host


class MeshcatServer:
    """meshcat's web server and ZeroMQ bridge, run in a background thread on a chosen port.

    meshcat's own ``ZMQWebSocketBridge`` picks the first free port from 7000 by itself; this
    class binds exactly the requested host and port (0: any free port), so a port in use is
    reported instead of silently moved. The ZeroMQ side listens on a free loopback port only.

    Args:
        host: Address to listen on, e.g. ``127.0.0.1`` or ``0.0.0.0``.
        port: TCP port of the web page; 0 lets the system pick a free one.

    Attributes:
        host: The address listened on.
        port: The TCP port listened on (the one picked, for ``port=0``).
        zmq_url: Where `meshcat.Visualizer` clients connect.
        url: The page to open in a browser.

    Raises:
        PortInUseError: ``port`` is in use.
        OSError: Any other failure to listen (unknown host, privileged port, …).
    """

    def __init__(self, host: str = DEFAULT_HOST, port: int = DEFAULT_PORT) -> None:
        import tornado.netutil

        if not 0 <= int(port) <= 65535:
            raise ParameterError("port", port, "an integer from 0 to 65535")
        try:
            self._sockets = tornado.netutil.bind_sockets(int(port), address=host or None)
        except OSError as exc:
            if exc.errno == errno.EADDRINUSE:
                raise PortInUseError(host, int(port)) from exc
            raise
        self.host = host
        self.port = int(self._sockets[0].getsockname()[1])
        #: The addresses actually listened on, e.g. ``["0.0.0.0:7000", "[::]:7000"]``.
        self.bound = [
            (f"[{a}]" if ":" in a else a) + f":{p}"
            for a, p in (sock.getsockname()[:2] for sock in self._sockets)
        ]
        #: Whether only this machine can connect.
        self.loopback = all(is_loopback(sock.getsockname()[0]) for sock in self._sockets)
        self.url = f"http://{_url_host(host)}:{self.port}/static/"
        self.zmq_url = ""
        self.bridge = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self._stop: asyncio.Event | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._thread = threading.Thread(target=self._run, name="prlle-meshcat", daemon=True)
        self._thread.start()
        self._ready.wait()
        if self._error is not None:
            self._thread.join()
            raise self._error

    def _run(self) -> None:
        try:
            asyncio.run(self._main())
        except BaseException as exc:  # reported to the constructor if it failed while starting
            if not self._ready.is_set():
                self._error = exc
                self._ready.set()

    async def _main(self) -> None:
        import tornado.httpserver

        self._loop = asyncio.get_running_loop()
        self._stop = asyncio.Event()
        bridge = _make_bridge(self.url)
        self.zmq_url = bridge.zmq_url
        http = tornado.httpserver.HTTPServer(bridge.app)
        http.add_sockets(self._sockets)
        self.bridge = bridge
        self._ready.set()
        try:
            await self._stop.wait()
        finally:
            http.stop()
            for ws in list(bridge.websocket_pool):
                ws.close()
            await asyncio.wait_for(http.close_all_connections(), timeout=5.0)
            bridge.zmq_stream.close(linger=0)

    @property
    def running(self) -> bool:
        """Whether the server thread is serving."""
        return self._thread.is_alive()

    def close(self) -> None:
        """Stop serving and release the port; safe to call twice."""
        if self._loop is not None and self._stop is not None and self._thread.is_alive():
            with contextlib.suppress(RuntimeError):  # the loop may have just closed
                self._loop.call_soon_threadsafe(self._stop.set)
        self._thread.join(timeout=10.0)
        for sock in self._sockets:
            sock.close()


def import_meshcat():
    """Import meshcat without its DeprecationWarning about pyzmq's old event loop."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        import meshcat
        import meshcat.servers.zmqserver  # noqa: F401
    return meshcat


def _make_bridge(url: str):
    """A meshcat ``ZMQWebSocketBridge`` on a free loopback ZeroMQ port, without its own listener.

    Built without calling the bridge's constructor (which would listen on a port of its own
    choosing); it keeps every handler of meshcat's (scene cache, replay to new browser tabs).
    """
    import zmq

    import_meshcat()
    from meshcat.servers.tree import SceneTree
    from meshcat.servers.zmqserver import WebSocketHandler, ZMQWebSocketBridge

    class QuietWebSocketHandler(WebSocketHandler):
        """meshcat's handler, without a line on stderr per browser tab."""

        def open(self) -> None:  # noqa: D102
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_close(self) -> None:  # noqa: D102
            self.bridge.websocket_pool.discard(self)

        def on_message(self, message) -> None:  # noqa: D102
            # meshcat's handler prints and re-raises on anything but {"data": image}: a
            # traceback in the user's terminal per message. Drop malformed ones, one line each
            # (at most one line per connection, so a client cannot flood the terminal).
            try:
                payload = json.loads(message)
                data = payload["data"]
            except (TypeError, ValueError, KeyError):
                if not getattr(self, "_warned", False):
                    self._warned = True
                    peer = getattr(self.request, "remote_ip", "?")
                    print(
                        f"prlle view: dropped a malformed WebSocket message from {peer} "
                        "(further ones from this connection are dropped silently)",
                        file=sys.stderr,
                        flush=True,
                    )
                return
            self.bridge.send_image(data)

    class Bridge(ZMQWebSocketBridge):
        def __init__(self) -> None:  # deliberately not calling super().__init__
            import tornado.ioloop
            import tornado.web
            from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache

            self.host = "127.0.0.1"
            self.websocket_pool = set()
            self.app = tornado.web.Application(
                [
                    (
                        r"/static/(.*)",
                        StaticFileHandlerNoCache,
                        {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML},
                    ),
                    (r"/", QuietWebSocketHandler, {"bridge": self}),
                ],
                log_function=lambda handler: None,  # no access log on the terminal
            )
            self.ioloop = tornado.ioloop.IOLoop.current()
            self.zmq_socket, self.zmq_stream, _ = self.setup_zmq("tcp://127.0.0.1:*")
            self.zmq_url = self.zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
            self.fileserver_port = None
            self.web_url = url
            self.tree = SceneTree()

    return Bridge()
