"""A meshcat server bound to 127.0.0.1 only, running in a thread of this process.

meshcat-python's own server (``meshcat.servers.zmqserver``) is started as a separate process
in a session of its own, binds its web port on every interface (IPv4 and IPv6) while
printing a 127.0.0.1 URL, and outlives ``Visualizer.close()``. Here the same bridge class
(its ZMQ command handling, scene tree and websocket pool) is set up by hand instead:

- the web server listens on 127.0.0.1 only, and answers only requests whose ``Host`` header
  names the loopback (``127.0.0.1:PORT``, ``localhost:PORT``, ``[::1]:PORT``): any other
  gets 403, so a page of another site cannot reach the scene through a DNS-rebinding name.
  The websocket also refuses cross-origin pages (tornado's default origin check);
- a websocket message that is not a meshcat image reply is logged in one line and ignored;
- the ZMQ command socket is an ``inproc://`` endpoint of the context meshcat's client uses:
  it exists only inside this process, so no other local process can send it commands (there
  is no ZMQ port at all);
- the tornado loop runs in a thread that :meth:`MeshcatServer.stop` ends. Nothing outlives it.

With a ``page``, ``/static/`` serves the toolkit's page (:mod:`~spacearm_pin.viewer.page`: the
scene with its curves) instead of meshcat's ``index.html``, with headers that keep it out of
other sites' frames. With a ``poser``, ``POST /spacearm/pose`` poses the robot
(:mod:`~spacearm_pin.viewer.pose_endpoint`): the same Host check, and, since it changes the
scene, the server's secret token (:attr:`MeshcatServer.token`, written into the page it
serves), a JSON content type and no foreign origin.
"""

from __future__ import annotations

import asyncio
import json
import secrets
import socket
import sys
import threading
from collections.abc import Callable
from typing import Any

from ..exceptions import SpacearmError, SpacearmRuntimeError
from ..text import one_line
from .pose_endpoint import TOKEN_HEADER  # noqa: F401 - part of this module's interface

#: Host every socket is bound to.
LOOPBACK = "127.0.0.1"
#: First web port tried when none is given, and how many after it.
DEFAULT_PORT, PORT_ATTEMPTS = 7000, 100
#: Seconds to wait for the server thread to start or stop.
THREAD_TIMEOUT = 10.0
#: Path of the pose endpoint (live page's joint sliders).
POSE_ENDPOINT = "/spacearm/pose"
#: Headers of the served page: never cached, never inside another site's frame.
PAGE_HEADERS = {
    "Cache-Control": "no-store",
    "X-Frame-Options": "DENY",
    "Content-Security-Policy": "frame-ancestors 'none'",
    "Referrer-Policy": "no-referrer",
}


class PortError(SpacearmError):
    """The web port cannot be used.

    Attributes:
        port: the port.
        reason: why.
    """

    def __init__(self, port: int, reason: str):
        self.port = port
        self.reason = reason
        super().__init__(f"port {port}: {reason}")


def check_port(port: int) -> int:
    """A TCP port number, or :class:`PortError`."""
    if not 1 <= int(port) <= 65535:
        raise PortError(port, "expected a TCP port from 1 to 65535")
    return int(port)


def port_is_free(port: int) -> bool:
    """True when nothing listens on 127.0.0.1:port (a bind succeeds)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as probe:
        probe.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            probe.bind((LOOPBACK, port))
        except OSError:
            return False
    return True


def loopback_hosts(port: int) -> set[str]:
    """The ``Host`` header values the server accepts on ``port`` (lower case)."""
    names = [f"{host}:{port}" for host in ("127.0.0.1", "localhost", "[::1]")]
    if port == 80:
        names += ["127.0.0.1", "localhost", "[::1]"]
    return set(names)


def log_line(message: str) -> None:
    """One line on stderr from the server thread (``spacearm view: ...``)."""
    print(f"spacearm view: {one_line(message)}", file=sys.stderr, flush=True)


def _quiet_app(bridge, hosts: set[str], *, page: Callable[[str], str] | None = None, poser=None, token: str = ""):
    """Meshcat's web application on loopback Host headers only, without its prints and access log.

    Args:
        bridge: the ``ZMQWebSocketBridge``.
        hosts: accepted ``Host`` values (filled in once the port is bound).
        page: the page served at ``/static/`` (called with ``token``); ``None``: meshcat's own.
        poser: the pose endpoint's :class:`~spacearm_pin.viewer.posing.Poser`; ``None``: no endpoint.
        token: the server's secret, required on pose requests.
    """
    import logging

    import tornado.web
    from meshcat.servers.zmqserver import VIEWER_HTML, VIEWER_ROOT, StaticFileHandlerNoCache, WebSocketHandler

    def refuse_foreign_host(handler) -> None:
        host = handler.request.headers.get("Host", "").lower()
        if host not in hosts:
            raise tornado.web.HTTPError(403, "Host %r is not a loopback address of this server", host)

    class LoopbackStaticHandler(StaticFileHandlerNoCache):
        def prepare(self):
            refuse_foreign_host(self)

    class QuietWebSocketHandler(WebSocketHandler):
        def prepare(self):
            refuse_foreign_host(self)

        def open(self):
            self.bridge.websocket_pool.add(self)
            self.bridge.send_scene(self)

        def on_message(self, message):
            # the only message meshcat's page sends: {"type": "img", "data": "data:image/png;base64,..."},
            # the answer to a capture_image command (a ZMQ request waiting for its reply)
            try:
                data = json.loads(message)["data"]
                if not (isinstance(data, str) and "," in data):
                    raise ValueError("no image data")
            except (ValueError, KeyError, TypeError, RecursionError) as exc:
                log_line(f"ignored a websocket message that is not a meshcat image ({type(exc).__name__})")
                return
            if not getattr(self.bridge, "capture_pending", False):
                log_line("ignored an image on the websocket: none was asked for")
                return
            self.bridge.capture_pending = False
            try:
                self.bridge.send_image(data)
            except Exception as exc:  # a malformed data URL; the request is answered empty
                log_line(f"ignored a malformed image on the websocket ({type(exc).__name__})")
                self.bridge.zmq_stream.send(b"")

        def on_close(self):
            self.bridge.websocket_pool.discard(self)

    class PageHandler(tornado.web.RequestHandler):
        def prepare(self):
            refuse_foreign_host(self)

        def get(self):
            for name, value in PAGE_HEADERS.items():
                self.set_header(name, value)
            self.set_header("Content-Type", "text/html; charset=utf-8")
            self.finish(page(token))

    logging.getLogger("tornado.access").setLevel(logging.ERROR)
    logging.getLogger("tornado.general").setLevel(logging.ERROR)
    routes: list[tuple] = []
    if page is not None:
        routes.append((r"/static/(?:index\.html)?", PageHandler))
    if poser is not None:
        from .pose_endpoint import pose_handler

        routes.append((POSE_ENDPOINT, pose_handler(bridge, hosts, token, poser, refuse_foreign_host)))
    routes += [
        (r"/static/(.*)", LoopbackStaticHandler, {"path": VIEWER_ROOT, "default_filename": VIEWER_HTML}),
        (r"/", QuietWebSocketHandler, {"bridge": bridge}),
    ]
    return tornado.web.Application(routes)


class MeshcatServer:
    """meshcat's websocket/ZMQ bridge on loopback, in a background thread.

    Args:
        port: web port; ``None`` takes the first free one from :data:`DEFAULT_PORT`.
        serve_web: listen for browsers; ``False`` only takes ZMQ commands (static export).
        page: the page to serve at ``/static/``, from the server's token (``None``: meshcat's).
        poser: serve :data:`POSE_ENDPOINT` with this :class:`~spacearm_pin.viewer.posing.Poser`.

    Attributes:
        token: a fresh secret of this server, required on pose requests.

    Raises:
        PortError: the given port is busy or invalid, or no port was free.
    """

    def __init__(
        self, port: int | None = None, *, serve_web: bool = True, page: Callable[[str], str] | None = None, poser=None
    ):
        self._requested = None if port is None else check_port(port)
        self._serve_web = serve_web
        self._page, self._poser = page, poser
        self.token = secrets.token_urlsafe(32)
        self._thread: threading.Thread | None = None
        self._ready = threading.Event()
        self._error: BaseException | None = None
        self._bridge: Any = None
        self._http: Any = None
        self._loop: asyncio.AbstractEventLoop | None = None
        self.port: int | None = None
        self.zmq_url: str = ""

    @property
    def web_url(self) -> str:
        """URL of the viewer page."""
        return f"http://{LOOPBACK}:{self.port}/static/"

    def start(self) -> MeshcatServer:
        """Start serving; returns when the sockets are bound."""
        self._thread = threading.Thread(target=self._run, name="meshcat-server", daemon=True)
        self._thread.start()
        if not self._ready.wait(THREAD_TIMEOUT):
            self.stop()
            raise SpacearmRuntimeError(f"the meshcat server did not start within {THREAD_TIMEOUT} s")
        if self._error is not None:
            self.stop()
            raise self._error
        return self

    def _bind_web(self, app) -> tuple[object, int]:
        candidates = [self._requested] if self._requested else range(DEFAULT_PORT, DEFAULT_PORT + PORT_ATTEMPTS)
        for port in candidates:
            try:
                return app.listen(port, address=LOOPBACK), port
            except OSError:
                if self._requested:
                    raise PortError(port, "is busy (another program listens on it); choose another --port") from None
        raise PortError(DEFAULT_PORT, f"no free port from {DEFAULT_PORT} to {DEFAULT_PORT + PORT_ATTEMPTS - 1}")

    def _run(self) -> None:
        try:
            import tornado.ioloop
            import zmq
            from meshcat.servers.tree import SceneTree
            from meshcat.servers.zmqserver import ZMQWebSocketBridge
            from zmq.eventloop.zmqstream import ZMQStream

            self._loop = asyncio.new_event_loop()
            asyncio.set_event_loop(self._loop)
            from meshcat.visualizer import ViewerWindow

            bridge = ZMQWebSocketBridge.__new__(ZMQWebSocketBridge)
            bridge.host = LOOPBACK
            bridge.websocket_pool = set()
            bridge.tree = SceneTree()
            bridge.capture_pending = False
            hosts: set[str] = set()
            bridge.app = _quiet_app(bridge, hosts, page=self._page, poser=self._poser, token=self.token)
            bridge.ioloop = tornado.ioloop.IOLoop.current()
            if self._serve_web:
                self._http, self.port = self._bind_web(bridge.app)
                hosts |= loopback_hosts(self.port)
            bridge.fileserver_port = self.port
            bridge.web_url = self.web_url
            # inproc: reachable only from this process, through the context meshcat's client connects with
            zmq_socket = ViewerWindow.context.socket(zmq.REP)
            zmq_socket.setsockopt(zmq.LINGER, 0)
            zmq_socket.bind(f"inproc://spacearm-meshcat-{secrets.token_hex(8)}")
            bridge.zmq_socket = zmq_socket
            bridge.zmq_stream = ZMQStream(zmq_socket)

            def handle_zmq(frames, bridge=bridge):
                if frames and frames[0] == b"capture_image":
                    bridge.capture_pending = True
                bridge.handle_zmq(frames)

            bridge.zmq_stream.on_recv(handle_zmq)
            bridge.zmq_url = zmq_socket.getsockopt(zmq.LAST_ENDPOINT).decode()
            self.zmq_url = bridge.zmq_url
            self._bridge = bridge
        except BaseException as exc:  # reported to start()
            self._error = exc
            self._ready.set()
            return
        self._ready.set()
        try:
            self._loop.run_forever()
        finally:
            if self._http is not None:
                self._http.stop()
            for ws in list(bridge.websocket_pool):
                ws.close()
            bridge.zmq_stream.close()
            self._loop.run_until_complete(self._loop.shutdown_asyncgens())
            self._loop.close()

    def stop(self) -> None:
        """Stop serving, close every socket and end the thread."""
        if self._loop is not None and self._thread is not None and self._thread.is_alive():
            self._loop.call_soon_threadsafe(self._loop.stop)
            self._thread.join(THREAD_TIMEOUT)

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
