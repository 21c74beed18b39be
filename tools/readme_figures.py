"""Fill the README's figure blocks from ``reports/*.json``, or check that they agree.

    python -m tools.readme_figures --check   # exit 1 naming each block that disagrees
    python -m tools.readme_figures --write   # rewrite the blocks in place (``make readme``)

A block in a Markdown file is::

    <!-- figures:KIND reports/FILE.json -->
    ... generated, never edited by hand ...
    <!-- /figures -->

``KIND`` names a renderer in ``RENDERERS``; the path is relative to the repository root.
Renderers read the report's rows per model from the report itself (``models``, or the keys
of its tables), so a report with more models or more fields renders without a change here;
a column whose field no model has any more is an error naming the report and the field, so
a renamed field cannot silently turn a column into dashes.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from navviz.errors import NavvizError

ROOT = Path(__file__).resolve().parent.parent
BLOCK = re.compile(r"(<!-- figures:(?P<kind>[a-z_]+) (?P<src>\S+) -->\n)(?P<body>.*?)(<!-- /figures -->)", re.S)


class FiguresError(NavvizError):
    """A report that cannot fill a README block (missing file, field or section)."""


@dataclass(frozen=True)
class Column:
    """One column of a per-model table: its header and how to read a cell from the report."""

    header: str
    cell: Callable[[dict[str, Any], str], str | None]  # (report, model) -> text, None if absent


def _get(d: Any, *keys: str | int) -> Any:
    """``d[k0][k1]...``, or None where a key is missing."""
    for k in keys:
        if isinstance(d, dict) and k in d:
            d = d[k]
        elif isinstance(d, list) and isinstance(k, int) and -len(d) <= k < len(d):
            d = d[k]
        else:
            return None
    return d


def _num(x: Any, nd: int) -> str:
    """A figure with ``nd`` decimals; "-" for NaN (a metric with nothing to measure)."""
    if isinstance(x, bool) or not isinstance(x, int | float):
        raise TypeError(f"not a number: {x!r}")
    return "-" if not math.isfinite(x) else f"{x:.{nd}f}"


def _field(*keys: str | int, nd: int = 1, paper: tuple[str | int, ...] | None = None) -> Callable:
    """A cell from ``report[keys[0]][model][keys[1:]]``, with the paper's figure in brackets."""

    def cell(rep: dict[str, Any], model: str) -> str | None:
        v = _get(rep, keys[0], model, *keys[1:])
        if v is None:
            return None
        text = _num(v, nd)
        ref = _get(rep, keys[0], model, *paper) if paper else None
        return f"{text} ({_num(ref, nd)})" if isinstance(ref, int | float) else text

    return cell


def _largest_error(rep: dict[str, Any]) -> str | None:
    """The largest GPS error (metres, as the report's key) of the IOU-vs-error curve."""
    keys = {k for m in (_get(rep, "iou_vs_gps_error") or {}).values() if isinstance(m, dict) for k in m}
    return max(keys, key=float) if keys else None




def _iou_at_largest(rep: dict[str, Any], model: str) -> str | None:
    e = _largest_error(rep)
    v = _get(rep, "iou_vs_gps_error", model, e) if e is not None else None
    return None if v is None else _num(v, 1)


def _compliance(rep: dict[str, Any], model: str) -> str | None:
    row = _get(rep, "compliance", model)
    if not isinstance(row, dict) or "pct" not in row:
        return None
    lo, hi = (_get(row, "interval_95_pct", 0), _get(row, "interval_95_pct", 1))
    ci = f"; {_num(lo, 0)}-{_num(hi, 0)}" if lo is not None and hi is not None else ""
    return f"{_num(row['pct'], 1)} ({row.get('probes', '?')}{ci})"


def _models(rep: dict[str, Any], src: str) -> list[str]:
    """The report's models in its own order, then any that only its tables name."""
    names = list(rep.get("models") or [])
    for table in ("table_I", "table_III", "compliance"):
        names += [m for m in (rep.get(table) or {}) if m not in names]
    if not names:
        raise FiguresError(f"{src}: names no models (no 'models' list and no table_I)")
    return names


def _table(rep: dict[str, Any], src: str, columns: Sequence[Column]) -> list[str]:
    """A Markdown table, one row per model; a column no model has is an error."""
    models = _models(rep, src)
    cells: dict[str, list[str | None]] = {}
    for c in columns:
        try:
            cells[c.header] = [c.cell(rep, m) for m in models]
        except TypeError as e:
            raise FiguresError(f"{src}: column {c.header!r}: {e}") from None
    for header, col in cells.items():
        if all(v is None for v in col):
            raise FiguresError(f"{src}: no model has the field of column {header!r} (renamed or removed?)")
    lines = ["| model | " + " | ".join(c.header for c in columns) + " |",
             "|---|" + "---|" * len(columns)]
    for i, m in enumerate(models):
        lines.append(f"| `{m}` | " + " | ".join(cells[c.header][i] or "-" for c in columns) + " |")
    return lines


def render_headline(rep: dict[str, Any], src: str) -> str:
    """The headline table of an evaluation report (``navviz evaluate --json``'s dict)."""
    e = _largest_error(rep)
    columns = [
        Column("IOU % (paper)", _field("table_I", "iou_pct", paper=("paper", 0))),
        Column("cover_rate % (paper)", _field("table_I", "cover_rate_pct", paper=("paper", 1))),
        Column("dyaw deg (paper)", _field("table_I", "dyaw_deg", paper=("paper", 2))),
        Column("NLL 5 m (paper)", _field("table_III", "nll_5m", nd=3, paper=("paper", "5m"))),
        Column(f"IOU % at {e} m GPS error" if e else "IOU % at GPS error", _iou_at_largest),
        Column("junctions followed % (probes; 95 % interval)", _compliance),
    ]
    stride = (rep.get("config") or {}).get("stride")
    every = "every frame" if stride == 1 else f"every {stride}th frame" if stride else "frames"
    md = Path(src).with_suffix(".md").as_posix()
    head = (f"From [`{md}`]({md}) (and [`.json`]({src})): {rep.get('frames', '?')} frames of `{Path(src).stem}` "
            f"({every}); at the precise pose unless a column says otherwise; a (paper) column gives the paper's figure in brackets.")
    return "\n".join([head, "", *_table(rep, src, columns)]) + "\n"


def render_honest(rep: dict[str, Any], src: str) -> str:
    """The honest evaluation's table (``navviz evaluate --honest``): every model beside the
    trivial baselines, precise pose and GPS-only, the normalised likelihood with its chance."""
    columns = [
        Column("IOU % precise", _field("table_I", "iou_pct")),
        Column("IOU % GPS-only", _field("gps_only", "iou_pct")),
        Column("cover_rate %", _field("table_I", "cover_rate_pct")),
        Column("nll_norm 5 m", _field("table_III_norm", "precise", "nll_norm_5m", nd=2)),
        Column("junctions followed % (probes; 95 % interval)", _compliance),
    ]
    stride = (rep.get("config") or {}).get("stride")
    chance = rep.get("chance_nll_norm") or {}
    ceiling: dict[str, Any] = next(iter((rep.get("ceiling") or {}).values()), {})
    md = Path(src).with_suffix(".md").as_posix()
    drives = ", ".join(f"`{d}`" for d in rep.get("sessions") or [Path(src).stem])  # (the drives it read)
    head = (f"[`{md}`]({md}): {rep.get('frames', '?')} frames (every {stride}th) of {drives}, "
            f"`{rep.get('instruction_style', '?')}` instructions. nll_norm at 5 m (lower is better): chance "
            f"{_num(chance.get('5m', float('nan')), 2)}. "
            f"Ceiling at the network's input: IOU {_num(ceiling.get('iou_pct', float('nan')), 1)} %.")
    return "\n".join([head, "", *_table(rep, src, columns)]) + "\n"


def render_bench(rep: dict[str, Any], src: str) -> str:
    """The benchmark table from a list of measured rows (``reports/benchmarks.json``)."""
    rows = rep.get("rows")
    if not isinstance(rows, list) or not rows:
        raise FiguresError(f"{src}: expected a non-empty 'rows' list")
    lines = ["| what | measured | target |", "|---|---|---|"]
    for i, r in enumerate(rows):
        missing = [k for k in ("what", "measured", "target") if not isinstance(r.get(k), str)]
        if missing:
            raise FiguresError(f"{src}: rows[{i}] lacks {', '.join(missing)}")
        what = f"{r['what']} (`{r['bench']}`)" if r.get("bench") else r["what"]
        lines.append(f"| {what} | {r['measured']} | {r['target']} |")
    note = rep.get("note")
    return "\n".join(([note, ""] if note else []) + lines) + "\n"


RENDERERS: dict[str, Callable[[dict[str, Any], str], str]] = {"headline": render_headline, "honest": render_honest,
                                                               "bench": render_bench}


def _load(src: str, root: Path) -> dict[str, Any]:
    path = root / src
    try:
        rep = json.loads(path.read_text())
    except FileNotFoundError:
        raise FiguresError(f"{src}: report not found") from None
    except json.JSONDecodeError as e:
        raise FiguresError(f"{src}: not valid JSON ({e})") from None
    if not isinstance(rep, dict):
        raise FiguresError(f"{src}: expected a JSON object")
    return rep


def fill(text: str, root: Path = ROOT) -> tuple[str, list[str]]:
    """The text with every block regenerated, and the blocks (``KIND SRC``) that changed."""
    changed: list[str] = []

    def sub(m: re.Match[str]) -> str:
        kind, src = m["kind"], m["src"]
        if kind not in RENDERERS:
            raise FiguresError(f"unknown figures block {kind!r} (known: {', '.join(RENDERERS)})")
        body = RENDERERS[kind](_load(src, root), src)
        if body != m["body"]:
            changed.append(f"{kind} {src}")
        return m.group(1) + body + m.group(5)

    return BLOCK.sub(sub, text), changed


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m tools.readme_figures", description=__doc__.splitlines()[0])
    mode = p.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true", help="exit 1 if a block disagrees with its report")
    mode.add_argument("--write", action="store_true", help="regenerate the blocks in place")
    p.add_argument("files", nargs="*", type=Path, default=[ROOT / "README.md"], help="Markdown files (default README.md)")
    args = p.parse_args(argv)
    bad = 0
    for path in args.files:
        try:
            text = path.read_text()
            new, changed = fill(text, ROOT)
        except (OSError, NavvizError) as e:
            print(f"readme_figures: error: {path}: {e}", file=sys.stderr)
            return 1
        if not BLOCK.search(text):
            print(f"readme_figures: {path}: no figures blocks", file=sys.stderr)
        if args.write and changed:
            _write_atomic(path, new)
            print(f"{path}: rewrote {', '.join(changed)}")
        elif changed:
            bad += 1
            print(f"{path}: disagrees with its report in {', '.join(changed)} (run `make readme`)", file=sys.stderr)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
