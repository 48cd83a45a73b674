"""The standalone Meshcat replay of a run (``--html``): Meshcat's recording, saved as one HTML
file, with an on-page legend (which colour is which configuration) and the replay's time.

Meshcat's own page (``Meshcat.StaticHtml()``) plays the recording; the legend and the
clock are a small overlay added to it, the clock reading the page's animation time
(``viewer.animator.time``, the simulated time [s]).
"""

from __future__ import annotations

import html
from typing import Sequence, Tuple

from ..core.files import write_text

#: The overlay's element ids (the tests and the browser check read them).
LEGEND_ID = "mlmpc-legend"
CLOCK_ID = "mlmpc-clock"


def legend_html(title: str, entries: Sequence[Tuple[str, str]], hint: str = "") -> str:
    """The overlay: a box at the top left with ``title`` (and a smaller ``hint`` below it),
    a colour swatch and name per ``(name, "#rrggbb")`` entry, and the clock, updated ten
    times a second."""
    rows = "".join(
        f'<div><span style="display:inline-block;width:14px;height:14px;margin-right:6px;'
        f'vertical-align:-2px;border:1px solid #333;background:{html.escape(colour)}">'
        f'</span>{html.escape(name)}</div>' for name, colour in entries)
    return (
        f'<div id="{LEGEND_ID}" style="position:fixed;left:10px;top:10px;z-index:10;'
        f'background:rgba(255,255,255,0.88);padding:8px 12px;border-radius:4px;'
        f'font:13px/1.45 sans-serif;color:#111;pointer-events:none">'
        f'<div style="font-weight:bold">{html.escape(title)}</div>'
        + (f'<div style="font-size:11px;color:#555">{html.escape(hint)}</div>' if hint else "")
        + f'{rows}'
        f'<div id="{CLOCK_ID}" style="margin-top:4px;font-family:monospace">t = 0.00 s</div>'
        f'</div>\n<script>\nsetInterval(function () {{\n'
        f'  var a = (typeof viewer !== "undefined") ? viewer.animator : null;\n'
        f'  if (a) {{ document.getElementById("{CLOCK_ID}").textContent =\n'
        f'    "t = " + Number(a.time).toFixed(2) + " s"; }}\n'
        f'}}, 100);\n</script>\n')


def replay_html(page: str, title: str, entries: Sequence[Tuple[str, str]],
                hint: str = "") -> str:
    """Meshcat's ``page`` with the legend and clock of :func:`legend_html` added."""
    overlay = legend_html(title, entries, hint)
    at = page.rfind("</body>")
    return page + overlay if at < 0 else page[:at] + overlay + page[at:]


def write_replay(meshcat, path: str, scenario, entries: Sequence[Tuple[str, str]]) -> None:
    """Writes ``meshcat``'s recording of ``scenario`` to ``path`` (atomically), with a legend
    of ``entries``: (configuration, colour) in the order they were flown."""
    hint = "drag to turn; Open Controls > Animations to replay"
    write_text(path, replay_html(meshcat.StaticHtml(), scenario.name, entries, hint))
