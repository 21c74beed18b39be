"""Rerun logging of drives, evaluations and web-tool sessions (reads every stage; nothing imports it).

- ``streams``: one ``log_<stream>(rec, ...)`` per stream; the entity-path table is its docstring.
- ``blueprint.build_blueprint()``: the default viewer layout.
- ``recording``: ``new_recording`` (always with a sink), ``log_session_static``, ``log_frame``
  with ``LoggedFrame``, ``close_recording``.
- ``export``: ``export_session`` / ``log_drive`` (``navviz export-rrd``), via ``stages.DriveStages``.
- ``evaluation``: ``log_evaluation`` and ``log_evaluation_file`` (``navviz evaluate --rrd``).
- ``recorder.SessionRecorder``: the web tool's record toggle; ``live.LiveViewer``: the viewer button.
- ``readback``: read an .rrd back with ``rerun.chunk.RrdReader`` (tests, bench, ``--summary``).
"""

from navviz.log.evaluation import log_evaluation, log_evaluation_file
from navviz.log.export import ExportResult, export_session, log_drive
from navviz.log.live import LiveViewer
from navviz.log.recorder import SessionRecorder
from navviz.log.recording import LoggedFrame, close_recording, log_frame, log_session_static, new_recording
from navviz.log.stages import ExportConfig
from navviz.log.streams import log_event

__all__ = [
    "ExportConfig", "ExportResult", "LoggedFrame", "LiveViewer", "SessionRecorder", "close_recording",
    "export_session", "log_drive", "log_evaluation", "log_evaluation_file", "log_event", "log_frame",
    "log_session_static", "new_recording",
]
