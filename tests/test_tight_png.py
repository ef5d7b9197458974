"""The one-draw tight PNG writer against matplotlib's own ``savefig(bbox_inches="tight")``."""

from __future__ import annotations

import numpy as np

from spacearm_pin.plots import _pyplot, write_tight_png


def _figure(outside: bool = False):
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(6, 4))
    t = np.linspace(0.0, 5.0, 400)
    for k, ax in enumerate(axes):
        ax.plot(t, np.sin((k + 1) * t), label="q1")
        ax.set_ylabel(f"angle {k} [rad]")
        ax.set_title(f"panel {k}")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle("a title at the top")
    fig.tight_layout()
    if outside:  # a note beyond the figure's right edge: only savefig's second draw shows it
        fig.text(1.05, 0.5, "a note beyond the right edge")
    return fig


def _read(path):
    import matplotlib.image

    return matplotlib.image.imread(path)


def _best_alignment(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute pixel difference of two images at the best shift of at most a pixel each way."""
    h, w = min(a.shape[0], b.shape[0]) - 2, min(a.shape[1], b.shape[1]) - 2
    return min(
        float(np.mean(np.abs(a[1 + dy : 1 + dy + h, 1 + dx : 1 + dx + w] - b[1 : 1 + h, 1 : 1 + w])))
        for dy in (-1, 0, 1)
        for dx in (-1, 0, 1)
    )


def test_the_same_picture_as_savefig_tight(tmp_path):
    plt = _pyplot()
    ours, theirs = _figure(), _figure()
    write_tight_png(ours, tmp_path / "ours.png", 110, {"key": "value"})
    theirs.savefig(tmp_path / "theirs.png", format="png", dpi=110, bbox_inches="tight")
    plt.close(ours)
    plt.close(theirs)
    a, b = _read(tmp_path / "ours.png"), _read(tmp_path / "theirs.png")
    assert abs(a.shape[0] - b.shape[0]) <= 2 and abs(a.shape[1] - b.shape[1]) <= 2, (a.shape, b.shape)
    assert _best_alignment(a, b) < 0.01
    from PIL import Image

    assert Image.open(tmp_path / "ours.png").text["key"] == "value"


def test_an_artist_outside_the_canvas_goes_through_savefig(tmp_path):
    plt = _pyplot()
    ours, theirs = _figure(outside=True), _figure(outside=True)
    write_tight_png(ours, tmp_path / "ours.png", 110)
    theirs.savefig(tmp_path / "theirs.png", format="png", dpi=110, bbox_inches="tight")
    plt.close(ours)
    plt.close(theirs)
    a, b = _read(tmp_path / "ours.png"), _read(tmp_path / "theirs.png")
    assert a.shape == b.shape and a.shape[1] > 6 * 110  # wider than the figure: the legend is in
    np.testing.assert_array_equal(a, b)
