"""The reproduction's eq. (7): printed, corrected and their difference, checked against Pinocchio.

The corrected equation and the difference are LaTeX written in the paper's notation
(``spacearm_pin/reproduce/eq7_correction.py``); here they are read back with the LaTeX model
reader and compared with Pinocchio's RNEA (the independent reference) on seeded states.
"""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from .cases import rng


@pytest.fixture(scope="module")
def found_and_robot():
    from spacearm_pin.model.robot import load_robot
    from spacearm_pin.reproduce.eq7_correction import eq7_correction

    robot = load_robot(with_visuals=False)
    return eq7_correction(robot), robot


def _numeric_tau2(latex_terms, robot):
    from spacearm_pin.reproduce.eq7_correction import _tau2
    from spacearm_pin.symbolic.symbols import joint_symbols, parameter_table

    expr = _tau2(" ".join(latex_terms), robot).xreplace(parameter_table(robot).substitutions())
    q, qd, qdd = joint_symbols(3)
    return sp.lambdify([*q, *qd, *qdd], expr, "numpy")


def test_the_corrected_eq7_is_pinocchios_tau2_and_the_difference_closes_the_gap(found_and_robot):
    import pinocchio as pin

    found, robot = found_and_robot
    assert found["checked"] is True and "derive" in found["source"]
    gen = rng(70)
    q, qd, qdd = (gen.uniform(-2, 2, size=(200, 3)) for _ in range(3))
    data = robot.model.createData()
    reference = np.array([pin.rnea(robot.model, data, q[i], qd[i], qdd[i])[1] for i in range(len(q))])
    corrected = _numeric_tau2(found["corrected"], robot)(*q.T, *qd.T, *qdd.T)
    printed = _numeric_tau2(found["printed"], robot)(*q.T, *qd.T, *qdd.T)
    difference = _numeric_tau2(found["difference"], robot)(*q.T, *qd.T, *qdd.T)
    scale = np.max(np.abs(reference))
    worst = int(np.argmax(np.abs(corrected - reference)))
    assert np.max(np.abs(corrected - reference)) < 1e-9 * scale, (q[worst], qd[worst], qdd[worst])
    assert np.max(np.abs(printed + difference - reference)) < 1e-9 * scale
    assert np.max(np.abs(printed - reference)) > 1.0  # the print is wrong: the check could fail
    assert len(found["difference"]) == len(found["difference_notes"]) == 6


def test_report_markdown_and_the_rendered_png(found_and_robot, tmp_path):
    from spacearm_pin.reproduce.eq7_correction import markdown, render_png

    found, _ = found_and_robot
    text = "\n".join(markdown(found))
    assert text.count("$$") == 6 and r"\tau_2 = " in text and r"\Delta\tau_2 = " in text
    assert r"- 2m_{3}l_{2}l_{3c}s_{3}\dot{\theta}_{2}\dot{\theta}_{3}" in text  # the Coriolis factor 2
    path = tmp_path / "eq7.png"
    render_png(found, path)
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10_000
    import matplotlib.image

    image = matplotlib.image.imread(path)
    assert image.shape[0] > 300 and image.shape[1] > 1000
    assert np.mean(image[..., :3]) < 0.999  # something is drawn (not a blank page)
