"""What ``run_frame`` needs of a session, loaded once: the stages and their caches.

``FrameStages.open(session)`` loads the DTW alignment, the route points, the instruction
renderer, the cost-map builder (and the planner's lattice on first use) and holds the
``Predictors``; its ``FrameCache`` keeps the parts of recent frames whose inputs did not
change (a probe change re-renders only the instruction, a late weak label recomputes only
the metrics). ``with_alignment`` gives the stages of an edited alignment: what depends on it
(instructions and everything after) starts afresh, the frame's sensor inputs are kept.
"""

from __future__ import annotations

import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field, replace
from typing import TypeVar

import numpy as np

from navviz.costmap import CostMapBuilder, CostMapConfig, Lattice, PlannerConfig, build_lattice
from navviz.errors import NavvizError
from navviz.frame.predictors import Predictors
from navviz.labels import LabelConfig, PathLabel, weak_label
from navviz.model.path import PATH_THRESHOLD
from navviz.route import (
    Alignment,
    InstructionConfig,
    InstructionRenderer,
    RoutePoints,
    load_alignment,
    session_route_points,
)
from navviz.session import Session

T = TypeVar("T")


class FrameCache:
    """Small LRU caches by part ("inputs", "instruction", "prob", ...), behind one lock.

    ``capacity`` entries per part: enough for the web tool's few frames back and forth with
    a few probes each, and for the evaluation's conditions of one frame.
    """

    def __init__(self, capacity: int = 48) -> None:
        self.capacity = capacity
        self._parts: dict[str, OrderedDict[Hashable, object]] = {}
        self._lock = threading.Lock()

    def get(self, part: str, key: Hashable, make: Callable[[], T]) -> T:
        """The cached value of ``(part, key)``, made (outside the lock) when missing."""
        with self._lock:
            store = self._parts.setdefault(part, OrderedDict())
            if key in store:
                store.move_to_end(key)
                return store[key]  # type: ignore[return-value]
        value = make()
        self.put(part, key, value)
        return value

    def peek(self, part: str, key: Hashable) -> object | None:
        with self._lock:
            store = self._parts.get(part)
            return None if store is None else store.get(key)

    def put(self, part: str, key: Hashable, value: object) -> None:
        with self._lock:
            store = self._parts.setdefault(part, OrderedDict())
            store[key] = value
            store.move_to_end(key)
            while len(store) > self.capacity:
                store.popitem(last=False)

    def keeping(self, parts: tuple[str, ...]) -> FrameCache:
        """A new cache holding only ``parts`` of this one (shared entries, new lock)."""
        out = FrameCache(self.capacity)
        with self._lock:
            out._parts = {p: OrderedDict(s) for p, s in self._parts.items() if p in parts}
        return out


@dataclass
class FrameStages:
    """One session's loaded stages (see the module docstring)."""

    session: Session
    alignment: Alignment
    route_points: RoutePoints
    renderer: InstructionRenderer
    costmaps: CostMapBuilder
    predictors: Predictors
    label_config: LabelConfig = field(default_factory=LabelConfig)
    threshold: float = PATH_THRESHOLD  # path probability above which a pixel is path (``path_mask``)
    pose_xyzyaw: np.ndarray = field(default_factory=lambda: np.zeros((0, 4)))  # (N, 4) precise pose at frames
    gps_xy_m: np.ndarray = field(default_factory=lambda: np.zeros((0, 2)))  # (N, 2) GPS at frame stamps
    cache: FrameCache = field(default_factory=FrameCache)
    planner: PlannerConfig = field(default_factory=PlannerConfig)
    normalised_nll: bool = False  # also score nll_norm_5m / 10m (the honest evaluation; off in the page)
    # the geometric baseline's own route (xy (N, 2), arc length at each frame (N,)); None: the drawn route
    geometric_route: tuple[np.ndarray, np.ndarray] | None = None
    _lattice: list[Lattice] = field(default_factory=list, repr=False)

    @classmethod
    def open(cls, session: Session, predictors: Predictors | None = None, alignment: Alignment | None = None,
             threshold: float = PATH_THRESHOLD, label_config: LabelConfig | None = None,
             instruction_config: InstructionConfig | None = None,
             costmap_config: CostMapConfig | None = None, normalised_nll: bool = False) -> FrameStages:
        """Load the stages of ``session`` (its stored alignment unless one is given)."""
        if not 0.0 < threshold < 1.0:
            raise NavvizError(f"threshold: expected a value in (0, 1), got {threshold}")
        if alignment is None:
            alignment, _ = load_alignment(session.folder)
        return cls(
            session, alignment, session_route_points(session, alignment.settings),
            InstructionRenderer.for_session(session, alignment.settings, instruction_config or InstructionConfig()),
            CostMapBuilder(session.manifest.calibration, costmap_config or CostMapConfig()),
            predictors or Predictors(), label_config or LabelConfig(), threshold,
            session.pose_at_frames(), session.gps_at_frames(), normalised_nll=normalised_nll,
        )

    def with_alignment(self, alignment: Alignment) -> FrameStages:
        """The stages of an edited alignment; the frames' sensor inputs stay cached."""
        return replace(self, alignment=alignment, route_points=session_route_points(self.session, alignment.settings),
                       cache=self.cache.keeping(("inputs",)))

    @property
    def lattice(self) -> Lattice:
        """The planner's lattice (built on first use: ~0.1 s, the same for every frame)."""
        if not self._lattice:
            self._lattice.append(build_lattice(self.planner, self.costmaps.config.grid))
        return self._lattice[0]

    @property
    def cell_m(self) -> float:
        """The cost-map cell size: the human trajectory is resampled at it for the NLL."""
        return float(self.costmaps.config.grid.cell_m)

    def label(self, frame: int) -> PathLabel:
        """The weak label of ``frame`` (computed, not cached: the web tool has its own worker)."""
        return weak_label(self.session, frame, self.label_config)
