"""Reading a navviz ``.rrd`` back with rerun's own reader (``rerun.chunk.RrdReader``, 0.41).

Used by the tests, the benchmark and ``navviz export-rrd --summary``: which entities a file
holds, how many rows each has per timeline, the component values of one entity, and the
entity tree as text.
"""

from __future__ import annotations

from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rerun.chunk import RrdReader

from navviz.errors import NavvizError

STATIC = "<static>"


@dataclass(frozen=True)
class RrdSummary:
    """What an .rrd holds: ``rows[entity][timeline]`` = rows logged on that timeline
    (``STATIC`` for static rows), ``components[entity]`` = component column names."""

    path: Path
    application_id: str
    recordings: int
    blueprints: int
    rows: dict[str, dict[str, int]]
    components: dict[str, frozenset[str]]

    @property
    def entities(self) -> frozenset[str]:
        return frozenset(self.rows)


FOOTER_MAGIC = b"RRF2FOOT"  # an .rrd that rerun closed properly ends with this and a 4-byte version


def has_footer(path: Path | str) -> bool:
    """Whether ``path`` ends with rerun's footer (the writer finished; not cut off by a kill)."""
    with open(path, "rb") as f:
        f.seek(0, 2)
        if f.tell() < 12:
            return False
        f.seek(-12, 2)
        return f.read(8) == FOOTER_MAGIC


def _reader(path: Path | str, salvage: bool = False) -> RrdReader:
    """A reader of a complete .rrd; ``salvage`` also opens one without a footer (what a kill
    left), reading the messages that were written whole."""
    p = Path(path)
    if not p.is_file():
        raise NavvizError(f"{p}: no such .rrd file")
    if not salvage and not has_footer(p):
        raise NavvizError(f"{p}: incomplete .rrd (no footer: the writer was stopped before the end); "
                          "pass salvage=True to read what it holds")
    try:
        return RrdReader(p)
    except (RuntimeError, ValueError, OSError) as exc:
        raise NavvizError(f"{p}: unreadable .rrd ({exc})") from None


def read_rrd(path: Path | str, salvage: bool = False) -> RrdSummary:
    """Summarise the first recording of ``path`` (entities without the ``/`` prefix)."""
    try:
        return _summarise(path, _reader(path, salvage))
    except (RuntimeError, ValueError) as exc:  # rerun raises these for damaged messages
        raise NavvizError(f"{path}: unreadable .rrd ({exc})") from None


def _summarise(path: Path | str, reader: RrdReader) -> RrdSummary:
    recs = reader.recordings()
    if not recs:
        raise NavvizError(f"{path}: holds no recording")
    rows: dict[str, dict[str, int]] = defaultdict(lambda: defaultdict(int))
    comps: dict[str, set[str]] = defaultdict(set)
    for chunk in reader.stream(store=recs[0]):
        ent = chunk.entity_path.lstrip("/")
        if ent.startswith("__"):
            continue
        timelines = [STATIC] if chunk.is_static else chunk.timeline_names
        for t in timelines:
            rows[ent][t] += chunk.num_rows
        comps[ent].update(n for n in chunk.to_record_batch().schema.names
                          if ":" in n and n.split(":")[0] not in ("rerun.controls.RowId",))
    return RrdSummary(
        path=Path(path), application_id=recs[0].application_id, recordings=len(recs),
        blueprints=len(reader.blueprints()),
        rows={e: dict(t) for e, t in rows.items()}, components={e: frozenset(c) for e, c in comps.items()},
    )


def component_values(path: Path | str, entity: str, component: str, timeline: str = "frame",
                     salvage: bool = False) -> list[tuple[int | None, Any]]:
    """``(time, value)`` of every row of ``entity``'s ``component`` (e.g. "Scalars:scalars"),
    sorted by ``timeline`` (time None for static rows); values as Python lists."""
    reader = _reader(path, salvage)
    want = "/" + entity.lstrip("/")
    out: list[tuple[int | None, Any]] = []
    for chunk in reader.stream():
        if chunk.entity_path != want:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        values = batch.column(component).to_pylist()
        times = batch.column(timeline).cast("int64").to_pylist() if timeline in batch.schema.names else [None] * len(values)
        out.extend(zip(times, values))
    return sorted(out, key=lambda tv: -1 if tv[0] is None else tv[0])


def entity_tree(summary: RrdSummary) -> str:
    """The entity tree as indented text, each leaf with its rows per timeline and components."""
    lines: list[str] = []
    seen: set[str] = set()
    for ent in sorted(summary.rows):
        parts = ent.split("/")
        for depth in range(1, len(parts)):
            prefix = "/".join(parts[:depth])
            if prefix not in seen and prefix not in summary.rows:
                seen.add(prefix)
                lines.append("  " * (depth - 1) + parts[depth - 1] + "/")
        counts = ", ".join(f"{t}={n}" for t, n in sorted(summary.rows[ent].items()))
        arch = sorted({c.split(":")[0] for c in summary.components.get(ent, ())})
        lines.append("  " * (len(parts) - 1) + f"{parts[-1]}  [{counts}]  {' '.join(arch)}")
    return "\n".join(lines)


def recording_properties(path: Path | str, salvage: bool = False) -> dict[str, dict[str, Any]]:
    """The recording's properties (``rec.send_property``): name -> {field: value (as logged)}."""
    out: dict[str, dict[str, Any]] = {}
    for chunk in _reader(path, salvage).stream():
        if chunk.entity_path.startswith("/__properties/"):
            batch = chunk.to_record_batch()
            fields = {n.split(":")[-1]: batch.column(n).to_pylist()[-1] for n in batch.schema.names
                      if not n.startswith("rerun.controls")}
            out.setdefault(chunk.entity_path.removeprefix("/__properties/"), {}).update(fields)
    return out
