"""The live page's pose endpoint (``POST /spacearm/pose``) on the loopback server, and its checks.

A request is served only when it names the loopback in ``Host`` (the server's own check), comes
from no other origin (``Origin`` absent or the server's own, ``Sec-Fetch-Site`` absent,
``same-origin`` or ``none``), carries the server's secret token in :data:`TOKEN_HEADER`
(compared in constant time) and is ``application/json``; a browser sends a cross-site request
with a custom header or that content type only after a CORS preflight, which the server never
grants. The payload is checked by :class:`~spacearm_pin.viewer.posing.Poser`. Refusals are JSON
``{"error": ...}`` with 403 (Host, origin, token), 415 (content type), 400 or 422 (payload).

The scene is changed in the server's thread, straight into the bridge's scene tree and to every
open page (:class:`_BridgeWindow`): a ZMQ command cannot be sent from the thread that answers it.
"""

from __future__ import annotations

from collections.abc import Callable

from ..text import one_line

#: Header carrying the server's token on a pose request.
TOKEN_HEADER = "X-Spacearm-Token"


class _BridgeWindow:
    """A meshcat ``ViewerWindow`` that applies commands to the bridge itself, in the server's thread.

    The scene tree is updated and the command forwarded to every open page, as the bridge does
    for a ZMQ command (which cannot be sent from the thread that answers it).
    """

    def __init__(self, bridge):
        self.bridge = bridge

    def send(self, command) -> None:
        import umsgpack
        from meshcat.servers.tree import find_node

        data = command.lower()
        if data["type"] != "set_transform":
            raise ValueError(f"only set_transform is applied directly, not {data['type']}")
        frames = [data["type"].encode("utf-8"), data["path"].encode("utf-8"), umsgpack.packb(data)]
        path = [part for part in data["path"].split("/") if part]
        self.bridge.forward_to_websockets(frames)
        find_node(self.bridge.tree, path).transform = frames[2]


def pose_handler(bridge, hosts: set[str], token: str, poser: Callable, refuse_foreign_host: Callable):
    """The request handler of :data:`POSE_ENDPOINT` (see the module's docstring for what it refuses)."""
    import hmac

    import meshcat
    import tornado.web

    from .posing import PoseRequestError

    vis = meshcat.Visualizer(window=_BridgeWindow(bridge))

    class PoseHandler(tornado.web.RequestHandler):
        def prepare(self):
            refuse_foreign_host(self)
            origin = self.request.headers.get("Origin")
            if origin is not None and origin.lower() not in {f"http://{host}" for host in hosts}:
                raise tornado.web.HTTPError(403, reason="cross-origin request refused")
            if self.request.headers.get("Sec-Fetch-Site", "same-origin") not in ("same-origin", "none"):
                raise tornado.web.HTTPError(403, reason="cross-site request refused")
            given = self.request.headers.get(TOKEN_HEADER, "")
            if not hmac.compare_digest(given.encode("utf-8", "replace"), token.encode("utf-8")):
                raise tornado.web.HTTPError(403, reason=f"missing or wrong {TOKEN_HEADER}")

        def post(self):
            kind = self.request.headers.get("Content-Type", "").split(";")[0].strip().lower()
            if kind != "application/json":
                raise tornado.web.HTTPError(415, reason="expected Content-Type: application/json")
            try:
                q = poser.parse(self.request.body)
            except PoseRequestError as exc:
                raise tornado.web.HTTPError(exc.status, reason=exc.message) from None
            self.set_header("Cache-Control", "no-store")
            self.finish(poser(vis, q))

        def write_error(self, status_code, **kwargs):
            reason = self._reason
            exc = kwargs.get("exc_info", (None, None, None))[1]
            if isinstance(exc, tornado.web.HTTPError) and exc.reason is None and exc.log_message:
                reason = exc.log_message % exc.args  # the Host check's: names the Host refused
            self.finish({"error": one_line(reason)})

    return PoseHandler
