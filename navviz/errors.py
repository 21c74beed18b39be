"""The one error type for bad user input: it names the file and what is wrong."""

from __future__ import annotations

from pathlib import Path


class NavvizError(Exception):
    """A user-facing error; the CLI prints it in one line and exits non-zero."""


class SessionError(NavvizError):
    """A logged drive (or a file in it) is missing, malformed or inconsistent."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")


class MapError(NavvizError):
    """A map or route file (OSM, GPX, GeoJSON, CSV, road graph) is unreadable or unusable."""

    def __init__(self, path: Path | str, problem: str) -> None:
        self.path = Path(path)
        self.problem = problem
        super().__init__(f"{self.path}: {problem}")
