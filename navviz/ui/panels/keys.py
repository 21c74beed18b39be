"""The arrow keys belong to the timeline, not to viser's 3D camera.

viser's page turns its camera with the arrow keys from a ``keydown`` listener on the
document, whatever else listens (issue 21, item 5: stepping with the arrows also turned the
view). A small script in the tab stops the arrow keys on ``<body>``, where a key has already
reached the page's own widgets (a focused slider or box still moves with them) but not yet
the document, and hands them to viser's hotkeys on ``<html>`` without letting them bubble
on to the document: so ← / → trigger navviz's "step" commands and the camera ignores
them (↑ / ↓ do nothing; the mouse still orbits, and W/A/S/D/Q/E still fly).

The script rides in a GUI HTML element (viser sets its content as HTML; an ``<img>``
whose load fails runs its ``onerror``): pinned viser 1.1.1, checked end to end by
``tests/ui/test_browser_keys_lines.py``.
"""

from __future__ import annotations

from typing import Any

ARROWS = ("ArrowLeft", "ArrowRight", "ArrowUp", "ArrowDown")

_SCRIPT = (
    "if(!window.__navvizArrows){window.__navvizArrows=1;"
    "const K=new Set(ARROWS);"
    "document.body.addEventListener('keydown',e=>{"
    "if(!K.has(e.key))return;"
    "e.stopPropagation();"  # not to the document, where the camera listens
    "const t=e.target,g=t&&t.tagName;"
    "if(g==='INPUT'||g==='TEXTAREA'||g==='SELECT'||(t&&t.isContentEditable)"
    "||(t&&t.getAttribute&&t.getAttribute('role')==='slider'))return;"  # a widget's own key
    "document.documentElement.dispatchEvent(new KeyboardEvent('keydown',"
    "{key:e.key,code:e.code,bubbles:false,cancelable:true}));"  # viser's hotkeys, on <html> only
    "});}"
).replace("ARROWS", str(list(ARROWS)))


def html() -> str:
    """The HTML element that installs the script once per tab."""
    return f'<img alt="" src="data:," style="display:none" onerror="{_SCRIPT}">'


def install(client: Any) -> Any:
    """Add the (invisible) element to the tab's GUI; returns its handle."""
    return client.gui.add_html(html())
