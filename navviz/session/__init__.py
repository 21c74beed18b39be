"""Logged drives on disk: layout, manifest, the one writer, reader and validator."""

from navviz.session.layout import DrawnRoute, HeadingLabel, LaserScan
from navviz.session.manifest import SCHEMA_VERSION, Calibration, Counts, Georef, Manifest, Provenance
from navviz.session.reader import Session
from navviz.session.validate import summary, validate
from navviz.session.writer import SessionWriter, atomic_write_bytes

__all__ = [
    "SCHEMA_VERSION", "Calibration", "Counts", "DrawnRoute", "Georef", "HeadingLabel", "LaserScan",
    "Manifest", "Provenance", "Session", "SessionWriter", "atomic_write_bytes", "summary", "validate",
]
