"""The viewer's server under a probing client: loopback Host headers only, bad messages survive, no ZMQ port.

One ``spacearm view --demo`` runs as a subprocess for the whole module; plain HTTP and
websocket clients on 127.0.0.1 probe it (no browser needed). The last test stops it.
"""

from __future__ import annotations

import asyncio
import http.client
import json
import signal
import socket
import subprocess

import pytest
from tornado.httpclient import HTTPClientError, HTTPRequest
from tornado.websocket import websocket_connect

from spacearm_pin.viewer.server import MeshcatServer, port_is_free

from .hostile import interrupt, start_cli

BAD_MESSAGES = ["not json", "[1, 2]", json.dumps({"data": 3}), json.dumps({"type": "img", "data": "x,@@"}), "{" * 5000]


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server():
    port = _free_port()
    proc = start_cli(["view", "--demo", "--port", port, "--for", "120"])
    url = proc.stdout.readline().strip()
    if url != f"http://127.0.0.1:{port}/static/":
        proc.kill()
        raise AssertionError(f"no URL: {url!r} {proc.stderr.read()}")
    yield {"proc": proc, "port": port}
    if proc.poll() is None:
        proc.kill()
        proc.wait()


def _get(port: int, host: str | None, path: str = "/static/") -> int:
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    conn.putrequest("GET", path, skip_host=True)
    if host is not None:
        conn.putheader("Host", host)
    conn.endheaders()
    response = conn.getresponse()
    response.read()
    conn.close()
    return response.status


@pytest.mark.parametrize("host", ["127.0.0.1:{p}", "localhost:{p}", "[::1]:{p}", "LocalHost:{p}"])
def test_loopback_hosts_get_the_page(server, host):
    assert _get(server["port"], host.format(p=server["port"])) == 200
    assert _get(server["port"], host.format(p=server["port"]), "/static/main.min.js") == 200


@pytest.mark.parametrize(
    "host", ["evil.example:{p}", "rebind.evil.example", "127.0.0.1", "127.0.0.1:{q}", "localhost.evil:{p}", "", None]
)
def test_other_hosts_get_403(server, host):
    """DNS rebinding: a page of another site reaches 127.0.0.1 under its own name; refuse it."""
    host = None if host is None else host.format(p=server["port"], q=server["port"] + 1)
    refused = {403} if host is not None else {400, 403}  # no Host at all: tornado answers 400 itself
    assert _get(server["port"], host) in refused
    assert _get(server["port"], host, "/static/main.min.js") in refused


async def _websocket(port: int, host: str, origin: str | None = None, send: list[str] | None = None):
    headers = {"Host": host} | ({"Origin": origin} if origin else {})
    try:
        conn = await websocket_connect(HTTPRequest(f"ws://127.0.0.1:{port}/", headers=headers, connect_timeout=10))
    except HTTPClientError as exc:
        return exc.code
    first = await asyncio.wait_for(conn.read_message(), 20)
    for message in send or []:
        await conn.write_message(message)
    await asyncio.sleep(0.3)
    conn.close()
    return first


def test_websocket_loopback_only(server):
    port = server["port"]
    scene = asyncio.run(_websocket(port, f"127.0.0.1:{port}", origin=f"http://127.0.0.1:{port}"))
    assert isinstance(scene, bytes) and len(scene) > 1000  # the scene, sent on connecting
    assert asyncio.run(_websocket(port, f"evil.example:{port}", origin=f"http://evil.example:{port}")) == 403
    assert asyncio.run(_websocket(port, f"127.0.0.1:{port}", origin="http://evil.example")) == 403


def test_malformed_messages_are_ignored_and_the_server_goes_on(server):
    port = server["port"]
    host = f"localhost:{port}"
    assert isinstance(asyncio.run(_websocket(port, host, send=BAD_MESSAGES)), bytes)
    again = asyncio.run(_websocket(port, host))
    assert isinstance(again, bytes) and len(again) > 1000
    assert server["proc"].poll() is None


def _sockets(pid: int, kind: str) -> list[str]:
    out = subprocess.run(["ss", kind, "-pH"], capture_output=True, text=True, check=True).stdout
    return [line for line in out.splitlines() if f"pid={pid}," in line]


def test_only_the_web_port_listens(server):
    """The ZMQ command socket is in-process (inproc://): no TCP port, no unix socket."""
    listening = [line.split()[3] for line in _sockets(server["proc"].pid, "-ltn")]
    assert listening == [f"127.0.0.1:{server['port']}"], listening
    assert _sockets(server["proc"].pid, "-lx") == []
    with MeshcatServer(serve_web=False) as local:
        assert local.zmq_url.startswith("inproc://")


def test_sighup_stops_it_cleanly_and_each_bad_message_was_one_line(server):
    """Runs last: stop the module's server and read what it printed."""
    code, _, err = interrupt(server["proc"], signal.SIGHUP)
    assert code == 0 and "Traceback" not in err, err
    contact = [line for line in err.splitlines() if line.startswith("CONTACT: ")]
    assert len(contact) == 1 and "link2" in contact[0], err  # the demo's motion enters the satellite (README)
    lines = [line for line in err.splitlines() if not line.startswith("CONTACT: ")]
    assert lines[0] == "serving on 127.0.0.1 only; Ctrl-C to stop" and lines[-1] == "stopped", lines
    ignored = [line for line in lines if line.startswith("spacearm view: ignored")]
    assert len(ignored) == len(BAD_MESSAGES) and len(lines) == len(ignored) + 2, lines
    assert port_is_free(server["port"])
