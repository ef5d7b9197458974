"""``assert_dynamics_match``: passes on a right model, fails naming joint, class and state."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from spacearm_pin import assert_dynamics_match, load_robot


def _rnea():
    model = load_robot(with_visuals=False).model
    data = model.createData()
    return lambda q, v, a: pin.rnea(model, data, q, v, a)


def test_passes_on_a_right_model():
    report = assert_dynamics_match(_rnea(), samples=100)
    assert report.passed


def test_failure_names_joint_class_worst_state_and_seed():
    rnea = _rnea()

    def wrong(q, v, a):
        return rnea(q, v, a) * np.array([1.0, 1.0, 1.001])

    with pytest.raises(AssertionError) as info:
        assert_dynamics_match(wrong, samples=100, seed=7)
    message = str(info.value)
    assert "joint 3 (joint3)" in message and "seed 7" in message
    assert "term off by" in message and "q=[" in message
    assert "joint 1" not in message and "joint 2 (" not in message
