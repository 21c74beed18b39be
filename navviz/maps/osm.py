"""OpenStreetMap files read and written with pyosmium (``osmium``).

``read_osm(path)`` returns the ways of an ``.osm`` (XML) or ``.osm.pbf`` file with their
tags and node locations (WGS84 degrees); ``write_osm(path, nodes, ways)`` writes one (the
simulator uses it for ``--osm-out``, the tests for fixtures). Only what a plan-view map
needs is kept: ways and their nodes, no relations.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import osmium
import osmium.osm.mutable as mut

from navviz.errors import MapError

__all__ = ["MapError", "NewWay", "OsmData", "OsmWay", "check_osm_suffix", "read_osm", "write_osm"]

SUFFIXES = (".osm", ".osm.pbf", ".pbf", ".osm.bz2", ".osm.gz")


@dataclass(frozen=True)
class OsmWay:
    """One way: ``node_ids (n,) int64``, ``lat_lon (n, 2) float64`` WGS84 degrees, tags."""

    way_id: int
    node_ids: np.ndarray
    lat_lon: np.ndarray
    tags: Mapping[str, str]

    @property
    def closed(self) -> bool:
        return len(self.node_ids) > 3 and int(self.node_ids[0]) == int(self.node_ids[-1])


@dataclass(frozen=True)
class OsmData:
    """The ways of an OSM file (those with at least two located nodes)."""

    path: Path
    ways: tuple[OsmWay, ...]

    def lat_lon_bounds(self) -> tuple[float, float, float, float]:
        """(lat_min, lon_min, lat_max, lon_max) over every way node."""
        ll = np.concatenate([w.lat_lon for w in self.ways])
        return float(ll[:, 0].min()), float(ll[:, 1].min()), float(ll[:, 0].max()), float(ll[:, 1].max())


def check_osm_suffix(path: Path) -> None:
    """Raise MapError unless ``path`` is named like an OSM file."""
    if not any(path.name.lower().endswith(s) for s in SUFFIXES):
        raise MapError(path, f"not an OpenStreetMap file (expected one of {', '.join(SUFFIXES)})")


def _way_of(obj: osmium.osm.Way) -> OsmWay | None:
    ids, ll = [], []
    for n in obj.nodes:
        if n.location.valid():
            ids.append(n.ref)
            ll.append((n.location.lat, n.location.lon))
    if len(ids) < 2:
        return None
    return OsmWay(int(obj.id), np.asarray(ids, np.int64), np.asarray(ll, np.float64), dict(obj.tags))


def read_osm(path: Path | str) -> OsmData:
    """The ways of ``path`` with node locations; raises MapError on a malformed or empty file."""
    path = Path(path)
    if not path.is_file():
        raise MapError(path, "no such file")
    check_osm_suffix(path)
    ways: list[OsmWay] = []
    try:
        for obj in osmium.FileProcessor(str(path), osmium.osm.NODE | osmium.osm.WAY).with_locations():
            if isinstance(obj, osmium.osm.Way):
                w = _way_of(obj)
                if w is not None:
                    ways.append(w)
    except (RuntimeError, ValueError, osmium.InvalidLocationError) as exc:
        raise MapError(path, f"malformed OpenStreetMap data ({str(exc).splitlines()[0] if str(exc) else type(exc).__name__})") from None
    if not ways:
        raise MapError(path, "no ways with located nodes (empty or not OpenStreetMap data)")
    return OsmData(path, tuple(ways))


@dataclass(frozen=True)
class NewWay:
    """A way to write: node ids in order and tags."""

    node_ids: Sequence[int]
    tags: Mapping[str, str]


def write_osm(path: Path | str, nodes_lat_lon: Mapping[int, tuple[float, float]], ways: Sequence[NewWay]) -> Path:
    """Write nodes (id -> (lat, lon) degrees) and ways as an OSM file (format from the suffix).

    Written to a temporary name beside ``path`` and renamed over it (all or nothing).
    """
    path = Path(path)
    check_osm_suffix(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".tmp-{path.name}")
    tmp.unlink(missing_ok=True)
    writer = osmium.SimpleWriter(str(tmp))
    try:
        for nid in sorted(nodes_lat_lon):
            lat, lon = nodes_lat_lon[nid]
            writer.add_node(mut.Node(id=int(nid), location=(float(lon), float(lat)), version=1,
                                     changeset=1, uid=1, user="navviz", timestamp="2026-01-01T00:00:00Z"))
        for k, w in enumerate(ways, start=1):
            writer.add_way(mut.Way(id=k, nodes=[int(n) for n in w.node_ids], tags=dict(w.tags), version=1,
                                   changeset=1, uid=1, user="navviz", timestamp="2026-01-01T00:00:00Z"))
    finally:
        writer.close()
    tmp.replace(path)
    return path
