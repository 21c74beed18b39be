"""The importers' one error: which file, which topic / frame / message, and what is wrong."""

from __future__ import annotations

from pathlib import Path

from navviz.errors import NavvizError


class ImportInputError(NavvizError):
    """Bad input to an importer: ``"<file>: <where>: <problem>"`` in one line."""

    def __init__(self, path: Path | str, where: str, problem: str) -> None:
        self.path, self.where, self.problem = Path(path), where, problem
        super().__init__(f"{path}: {where}: {problem}" if where else f"{path}: {problem}")
