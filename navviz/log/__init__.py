"""Rerun logging of drives, evaluations and web-tool sessions (reads every stage; nothing imports it).

- ``streams``: one ``log_<stream>(rec, ...)`` per stream; the entity-path table is its docstring.
- ``blueprint.build_blueprint()``: the default viewer layout.
- ``recording``: ``new_recording`` (always with a sink), ``log_session_static``, ``log_frame``
  with ``LoggedFrame``, ``close_recording``.
- ``export``: ``export_session`` / ``log_drive`` (``navviz export-rrd``), via ``stages.DriveStages``.
- ``evaluation``: ``log_evaluation`` and ``log_evaluation_file`` (``navviz evaluate --rrd``).
- ``recorder.SessionRecorder``: the web tool's record toggle; ``live.LiveViewer``: the viewer button.
- ``readback``: read an .rrd back with ``rerun.chunk.RrdReader`` (tests, bench, ``--summary``).

rerun is imported on first use of a name below (the CLI reads ``live.DEFAULT_CONNECT_URL`` for
its --help and starts without it).
"""

from typing import Any

_LAZY = {"log_evaluation": "evaluation", "log_evaluation_file": "evaluation", "ExportResult": "export",
         "export_session": "export", "log_drive": "export", "LiveViewer": "live", "SessionRecorder": "recorder",
         "LoggedFrame": "recording", "close_recording": "recording", "log_frame": "recording",
         "log_session_static": "recording", "new_recording": "recording", "ExportConfig": "stages",
         "log_event": "streams"}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"navviz.log.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'navviz.log' has no attribute {name!r}")


__all__ = [
    "ExportConfig", "ExportResult", "LoggedFrame", "LiveViewer", "SessionRecorder", "close_recording",
    "export_session", "log_drive", "log_evaluation", "log_evaluation_file", "log_event", "log_frame",
    "log_session_static", "new_recording",
]
