"""navviz reaches into viser's internals in two places, both in ``navviz.ui.panels.common``.
``echo`` -> ``_queue_update``: checked here, it still queues one update message carrying the
handle's value to the browsers; a viser upgrade that renames or changes it fails here, not in
a user's page (the browser tests of the crossing edits cover the effect end to end).
``send_now`` reads the client's message buffer; without it, it only flushes, and
``tests/ui/test_browser_scene_fast.py`` covers its effect (the split batches) in the page."""

from __future__ import annotations

import viser
from uihelpers import free_port
from viser._messages import GuiUpdateMessage

from navviz.ui.panels.common import echo


def test_echo_queues_the_value_through_viser() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        box = server.gui.add_number("frame", 7, step=1)
        sent: list[object] = []
        ws = server.gui._websock_interface  # observed, not replaced: the real send still runs
        real = ws.queue_message

        def spy(message: object) -> None:
            sent.append(message)
            real(message)

        ws.queue_message = spy  # type: ignore[method-assign]
        echo(box)
        updates = [m for m in sent if isinstance(m, GuiUpdateMessage)]
        assert len(updates) == 1
        assert updates[0].uuid == box._impl.uuid and updates[0].updates == {"value": 7}
    finally:
        server.stop()
