"""The live page's pose endpoint: tool positions against an independent FK, and what it refuses (no browser).

Each robot's scene is drawn into an in-process server (as ``spacearm view`` does); plain HTTP
clients post to ``/spacearm/pose``. The reference FK is yourdfpy's ``get_transform``, reading
the URDF on its own (not Pinocchio, not the code under test).
"""

from __future__ import annotations

import http.client
import json
import re

import numpy as np
import pytest

from spacearm_pin import find_robot_urdf, load_robot
from spacearm_pin.viewer.page import live_page
from spacearm_pin.viewer.posing import Poser
from spacearm_pin.viewer.scene import Motion, build_scene, page_data
from spacearm_pin.viewer.server import POSE_ENDPOINT, TOKEN_HEADER, MeshcatServer

#: Agreement [m] of the tool position with yourdfpy's FK.
FK_TOL = 1e-9
#: Random poses per robot (seeded).
POSES = 5


def _serve(robot, motion, floating=None):
    poser = Poser(robot, motion, floating=floating)
    data = page_data(robot, motion)

    def page(token):
        return live_page(data | {"live": poser.slider_data(POSE_ENDPOINT, token)})

    server = MeshcatServer(page=page, poser=poser)
    server.start()
    vis = build_scene(server.zmq_url, robot, motion, floating=floating)
    vis.window.zmq_socket.close()
    return server, poser


def _motion(robot):
    q = np.zeros((2, robot.model.nv))
    return Motion(np.array([0.0, 1.0]), q, np.zeros((0, 3)), np.zeros((0, 3)), None)


@pytest.fixture(scope="module", params=["arm", "ur5", "arm floating"])
def served(request):
    if request.param == "ur5":
        robot = load_robot(find_robot_urdf("ur5"))
        server, poser = _serve(robot, _motion(robot))
    elif request.param == "arm":
        robot = load_robot()
        server, poser = _serve(robot, _motion(robot))
    else:
        from spacearm_pin.model.floating import load_floating_robot

        robot, floating = load_robot(), load_floating_robot()
        motion = Motion(
            np.array([0.0, 1.0]), np.zeros((2, 3)), np.zeros((0, 3)), np.zeros((0, 3)), None,
            base_pose=np.array([[0.1, 0.0, 0.0, 0, 0, np.sin(0.2), np.cos(0.2)]] * 2),
        )  # fmt: skip
        server, poser = _serve(robot, motion, floating)
    yield {"server": server, "poser": poser, "robot": robot, "name": request.param}
    server.stop()


def _post(port, body, *, token=None, host=None, kind="application/json", extra=None):
    conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    headers = {"Host": host or f"127.0.0.1:{port}", "Content-Type": kind} | (extra or {})
    if token is not None:
        headers[TOKEN_HEADER] = token
    payload = body if isinstance(body, bytes) else json.dumps(body).encode()
    conn.request("POST", POSE_ENDPOINT, body=payload, headers=headers)
    response = conn.getresponse()
    text = response.read().decode()
    conn.close()
    return response.status, json.loads(text)


def _yourdfpy_position(urdf_path, joint_names, q, frame, base):
    import yourdfpy

    urdf = yourdfpy.URDF.load(str(urdf_path), build_scene_graph=True, load_meshes=False)
    urdf.update_cfg(dict(zip(joint_names, q, strict=True)))
    return urdf.get_transform(frame_to=frame, frame_from=base)[:3, 3]


def test_the_page_carries_the_token_and_slider_ranges(served):
    server = served["server"]
    conn = http.client.HTTPConnection("127.0.0.1", server.port, timeout=10)
    conn.request("GET", "/static/")
    response = conn.getresponse()
    html = response.read().decode()
    assert response.status == 200 and response.getheader("X-Frame-Options") == "DENY"
    assert server.token in html and 'id="spacearm-sliders"' in html
    data = json.loads(re.search(r'<script type="application/json" id="spacearm-data">(.*?)</script>', html).group(1))
    joints = data["live"]["joints"]
    lower, upper = served["robot"].model.lowerPositionLimit, served["robot"].model.upperPositionLimit
    assert [j["min"] for j in joints] == list(lower) and [j["max"] for j in joints] == list(upper)


def test_posted_poses_give_the_tool_position_of_an_independent_fk(served):
    server, poser, robot = served["server"], served["poser"], served["robot"]
    rng = np.random.default_rng(1300)
    tree_before = _visual_transforms(server)
    for _ in range(POSES):
        q = rng.uniform(poser.lower, poser.upper)
        status, body = _post(server.port, {"q": q.tolist()}, token=server.token)
        assert status == 200, body
        expected = _yourdfpy_position(robot.path, robot.joint_names, q, body["frame"], body["base_frame"])
        np.testing.assert_allclose(body["position"], expected, atol=FK_TOL, rtol=0)
    assert body["frame"] == ("tool0" if served["name"] == "ur5" else "tool")
    assert _visual_transforms(server) != tree_before  # the scene's robot was moved there
    status, body = _post(server.port, {"q": poser.upper.tolist()}, token=server.token)  # the sliders' ends
    assert status == 200


def _visual_transforms(server):
    from meshcat.servers.tree import find_node, walk

    visuals = find_node(server._bridge.tree, ["meshcat", "spacearm", "visuals"])
    return [node.transform for node in walk(visuals)]


@pytest.mark.parametrize(
    ("body", "status", "fragment"),
    [
        (b"not json", 400, "expected JSON"),
        ([0.1, 0.2, 0.3], 400, "expected JSON"),
        ({"q": "0.1,0.2"}, 400, "expected JSON"),
        ({"q": [True] * 3}, 400, "expected JSON"),
        ({"q": [0.1, 0.2]}, 422, "2 joint value(s), expected"),
        (b'{"q": [NaN, 0, 0, 0, 0, 0]}', 422, "is not finite"),
        ({"q": [10.0] * 6}, 422, "outside its range"),
        (b"[" * 100_000, 400, "MAX_POSE_BYTES"),
        (b'{"q": [1' + b"0" * 400 + b"]}", 422, "an integer of 401 digits is outside its range"),  # found by fuzzing
    ],
)
def test_bad_payloads_get_a_clear_4xx(served, body, status, fragment):
    server, nv = served["server"], served["robot"].model.nv
    if isinstance(body, dict) and isinstance(body["q"], list) and len(body["q"]) in (3, 6):
        body = {"q": body["q"][:1] * nv}
    if isinstance(body, bytes) and body.startswith(b'{"q": [NaN'):
        body = json.dumps({"q": [0.0] * nv}).replace("0.0", "NaN", 1).encode()
    if isinstance(body, bytes) and body.startswith(b'{"q": [1000'):
        body = body[:-2] + b", 0" * (nv - 1) + b"]}"
    got, reply = _post(server.port, body, token=server.token)
    assert got == status and fragment in reply["error"], reply


@pytest.mark.parametrize(
    ("change", "status"),
    [
        ({"token": None}, 403),
        ({"token": "wrong"}, 403),
        ({"host": "evil.example:{port}"}, 403),
        ({"host": "localhost.evil:{port}"}, 403),
        ({"extra": {"Origin": "http://evil.example"}}, 403),
        ({"extra": {"Origin": "null"}}, 403),
        ({"extra": {"Sec-Fetch-Site": "cross-site"}}, 403),
        ({"kind": "text/plain"}, 415),
        ({"kind": "application/x-www-form-urlencoded"}, 415),
    ],
)
def test_foreign_requests_are_refused(served, change, status):
    server, nv = served["server"], served["robot"].model.nv
    options = {"token": server.token} | change
    if options.get("host"):
        options["host"] = options["host"].format(port=server.port)
    before = _visual_transforms(server)
    got, reply = _post(server.port, {"q": [0.2] * nv}, **options)
    assert got == status and "error" in reply
    if "host" in change:  # the refusal names the Host it refused (fuzzing found a bare "Forbidden")
        assert options["host"] in reply["error"] and "loopback" in reply["error"], reply
    assert _visual_transforms(server) == before  # nothing moved
    same_origin = {"Origin": f"http://localhost:{server.port}", "Sec-Fetch-Site": "same-origin"}
    assert _post(server.port, {"q": [0.0] * nv}, token=server.token, extra=same_origin)[0] == 200
