"""Write CHANGELOG.md from the git history: ``python -m tools.changelog [REV] > CHANGELOG.md``.

Newest first, grouped by working session (commits less than ``GAP_MIN`` minutes apart) and,
within one, by the part of the tree a subject names (``ui: ...``). It follows the first parent
of REV (default ``main``), so a merged branch shows as its merge commit, whose subject says
what landed.
"""

from __future__ import annotations

import subprocess
import sys
from datetime import datetime

GAP_MIN = 45
MAX_SUBJECT = 150
HEADER = """# Changelog

From the git history (`python -m tools.changelog`), newest first, grouped by working session
(commits less than {gap} minutes apart) and, within one, by the part of the tree. Each line is a
commit's subject, shortened; `git show HASH` gives the whole message. Measured figures quoted in
a subject are those of its date ([docs/experiments.md](docs/experiments.md)).
"""


def _commits(rev: str) -> list[tuple[datetime, str, str]]:
    out = subprocess.run(["git", "log", "--first-parent", "--reverse", "--format=%ad%x09%h%x09%s",
                          "--date=format:%Y-%m-%d %H:%M", rev], check=True, capture_output=True, text=True).stdout
    rows = [line.split("\t", 2) for line in out.splitlines() if line]
    return [(datetime.strptime(d, "%Y-%m-%d %H:%M"), h, s) for d, h, s in rows]


def _short(s: str) -> str:
    return s if len(s) <= MAX_SUBJECT else s[:MAX_SUBJECT].rsplit(" ", 1)[0].rstrip(",;:(") + " ..."


def render(commits: list[tuple[datetime, str, str]]) -> str:
    """The Markdown of the changelog."""
    groups: list[list[tuple[datetime, str, str]]] = []
    for c in commits:
        if not groups or (c[0] - groups[-1][-1][0]).total_seconds() > GAP_MIN * 60:
            groups.append([])
        groups[-1].append(c)
    out = [HEADER.format(gap=GAP_MIN)]
    for g in reversed(groups):
        a, b = g[0][0], g[-1][0]
        out.append(f"## {a:%Y-%m-%d}, {a:%H:%M}-{b:%H:%M} ({len(g)} commits)\n")
        areas: dict[str, list[tuple[str, str]]] = {}
        for _, h, s in g:
            if s.startswith("merge "):
                area, rest = "merged", s
            else:
                area, _, rest = s.partition(":") if ":" in s[:40] else ("other", "", s)
            areas.setdefault(area.strip(), []).append((h, rest.strip() or s))
        for area in sorted(areas):
            out.append(f"**{area}**\n")
            out += [f"- {_short(s)} ({h})" for h, s in reversed(areas[area])]
            out.append("")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    sys.stdout.write(render(_commits(args[0] if args else "main")))
    return 0


if __name__ == "__main__":
    sys.exit(main())
