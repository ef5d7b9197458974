"""The browser page: meshcat's 3-D scene with the motion's curves beside it, in one HTML document.

The curves are drawn by a small script of our own on ``<canvas>`` elements
(``assets/page.js``, with ``assets/page.css``), not by embedding matplotlib figures:

- the cursor has to follow meshcat's animation at the screen's frame rate and a click has to
  map back to a time; on a canvas whose axes the script itself laid out, both are one line,
  where an SVG of matplotlib would need its axes bounds carried beside it and re-measured;
- the page stays small (a few kB of script; the data is the thinned curves as JSON,
  :mod:`~spacearm_pin.viewer.curves`) and needs no runtime dependency beyond meshcat's own
  bundled viewer;
- the same script serves the static file and the live server, which adds the joint sliders.

Everything is inlined (the static page) or served by the toolkit's own server from the
installed package (the live page): no CDN, no network.

The document's layout: ``#spacearm-scene`` (meshcat's ``#meshcat-pane``, and its controls) on
the left, ``#spacearm-side`` (a bar with the tool-axes button and the time, the sliders, the
plots) on the right; stacked on a window taller than wide. The satellite-axes button is removed
by the script when the page data has no ``satellite_axes_path`` (a fixed base).
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from ..exceptions import SpacearmRuntimeError

#: Folder of the page's script and style sheet (shipped inside the package).
ASSETS = Path(__file__).with_name("assets")
#: meshcat's scene element in its static export, replaced by the page's layout.
_PANE = re.compile(r'<div id="meshcat-pane">\s*</div>')


def _asset(name: str) -> str:
    return (ASSETS / name).read_text(encoding="utf-8")


def _json_script(data: dict[str, Any]) -> str:
    """Page data as a JSON script element (``<`` escaped: no ``</script>`` can end it early)."""
    text = json.dumps(data, separators=(",", ":"), allow_nan=False).replace("<", "\\u003c")
    return f'<script type="application/json" id="spacearm-data">{text}</script>'


def _layout(live: bool) -> str:
    sliders = '<div id="spacearm-sliders"></div>' if live else ""
    return (
        '<div id="spacearm-scene"><div id="meshcat-pane"></div></div>'
        '<div id="spacearm-side"><div id="spacearm-bar"><button id="spacearm-axes" type="button">tool axes'
        '</button><button id="spacearm-satellite-axes" type="button">satellite axes</button>'
        f'<span id="spacearm-time"></span></div>{sliders}<div id="spacearm-plots"></div></div>'
    )


def _tail(data: dict[str, Any]) -> str:
    """The style sheet, the data and the script, placed after meshcat's own."""
    return f"<style>{_asset('page.css')}</style>{_json_script(data)}<script>{_asset('page.js')}</script>"


def static_page(meshcat_html: str, data: dict[str, Any]) -> str:
    """Meshcat's self-contained export with the page's layout, curves and script.

    Args:
        meshcat_html: the result of ``Visualizer.static_html()``.
        data: ``{"curves": motion_curves(...) or None, "axes_path": [...] or None, "axes_visible": bool,
            "satellite_axes_path": [...] or None}``.

    Raises:
        SpacearmRuntimeError: the export has no ``#meshcat-pane`` element to build around (a
            meshcat version this page does not know).
    """
    html, count = _PANE.subn(_layout(live=False), meshcat_html, count=1)
    end = html.rfind("</body>")
    if count != 1 or end < 0:
        raise SpacearmRuntimeError('meshcat\'s static export has no <div id="meshcat-pane"> (another meshcat version)')
    return html[:end] + _tail(data) + html[end:]


def live_page(data: dict[str, Any]) -> str:
    """The live server's page: meshcat's viewer (``main.min.js`` from the server) connected to its websocket.

    Args:
        data: as for :func:`static_page`, plus ``"live"``: the slider ranges, the start pose, the
            endpoint and the server's token (:mod:`~spacearm_pin.viewer.posing`).
    """
    return (
        '<!DOCTYPE html><html><head><meta charset="utf-8"><title>spacearm view</title></head><body>'
        f'{_layout(live=True)}<script src="main.min.js"></script><script>'
        'var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));'
        'try { viewer.connect(); } catch (e) { console.info("not connected to the scene:", e); }'
        f"</script>{_tail(data)}</body></html>"
    )
