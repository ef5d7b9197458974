"""Figures: every panel has units, limits are drawn where they are near the curves, waypoints marked."""

from __future__ import annotations

import numpy as np
import pytest

from spacearm_pin import plots


@pytest.fixture
def captured(monkeypatch) -> dict:
    """The figure a plot function would have saved, under ``"fig"`` (nothing is written)."""
    kept: dict = {}

    def keep(fig, path):
        kept["fig"] = fig
        return path

    monkeypatch.setattr(plots, "_save", keep)
    return kept


def test_profile_figure_has_units_limit_lines_and_waypoint_marks(tmp_path, captured):
    t = np.linspace(0.0, 2.0, 50)
    q = np.column_stack([np.sin(t), 0.5 * t])
    qd = np.column_stack([np.cos(t), np.full_like(t, 0.5)])
    tau = np.column_stack([2 * np.cos(t), np.ones_like(t)])
    plots.plot_joint_motion(
        t, q, qd, tmp_path / "p.png", "test", tau=tau, units=["rad", "m"],
        limits={"lower": [-1.0, 0.0], "upper": [1.0, 1.0], "velocity": [1.5, np.inf], "effort": [1e6, 3.0],
                "tip_speed": 0.3, "power": None},
        marks=np.array([0.0, 1.0, 2.0]), tip_speed=0.2 * np.ones_like(t), power=np.abs(tau * qd).sum(axis=1),
    )  # fmt: skip
    axes = captured["fig"].axes
    labels = [ax.get_ylabel() for ax in axes]
    assert labels[0].startswith("position [rad or m]") and labels[2].startswith("torque [N m or N]")
    assert labels[3] == "tip speed [m/s]" and labels[4] == "power [W]"
    assert axes[-1].get_xlabel() == "t [s]"

    def horizontal(ax):
        return sorted(round(line.get_ydata()[0], 6) for line in ax.lines if len(set(line.get_ydata())) == 1
                      and len(line.get_xdata()) == 2 and line.get_linestyle() == "--")  # fmt: skip

    assert horizontal(axes[0]) == [-1.0, 0.0, 1.0, 1.0]  # both joints' ranges
    assert horizontal(axes[1]) == [-1.5, 1.5]  # joint 2 has no velocity limit
    assert horizontal(axes[2]) == [-3.0, 3.0]  # 1e6 N m is off scale: left out, and said
    # said above the panel, right-aligned (as a second line of the y label it ran into the next panel)
    assert "not drawn" not in labels[2] and "not drawn" in axes[2].get_title(loc="right")
    assert not any("not drawn" in ax.get_title(loc="right") for k, ax in enumerate(axes) if k != 2)
    fig = captured["fig"]
    fig.canvas.draw()
    from matplotlib.text import Text

    (note,) = [c for c in axes[2].get_children() if isinstance(c, Text) and "not drawn" in c.get_text()]
    box, below = note.get_window_extent(), axes[3].get_window_extent()
    assert box.y0 > below.y1  # above the next panel, not over it
    assert [text.get_text() for text in axes[0].get_legend().get_texts()] == ["joint 1", "joint 2"]
    assert horizontal(axes[3]) == [0.3] and horizontal(axes[4]) == []
    vertical = [line for line in axes[0].lines if line.get_linestyle() == ":"]
    assert len(vertical) == 3


def test_legends_use_the_joint_names_and_the_satellite_gets_its_panel(tmp_path, captured):
    t = np.linspace(0.0, 2.0, 50)
    q = np.column_stack([np.sin(t), 0.5 * t])
    angle, shift = 0.01 * t**2, 0.002 * t
    plots.plot_joint_motion(
        t, q, q, tmp_path / "p.png", "test", joint_names=["shoulder", "elbow"], satellite=(angle, shift)
    )
    axes = captured["fig"].axes
    assert [text.get_text() for text in axes[0].get_legend().get_texts()] == ["shoulder", "elbow"]
    rotation, displacement = axes[2], axes[3]  # the last panel and its right-hand twin
    assert rotation.get_ylabel() == "satellite rotation [deg]" and displacement.get_ylabel() == "displacement [mm]"
    np.testing.assert_allclose(rotation.lines[0].get_ydata(), np.degrees(angle))
    np.testing.assert_allclose(displacement.lines[0].get_ydata(), 1e3 * shift)
