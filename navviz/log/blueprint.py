"""The Rerun blueprint of a navviz recording: which views show which entities.

Left column: the camera with its overlays (prediction, real path) above the instruction and
the top-down cost map. Right column: the 3D world (map on the ground, trajectory, route,
vehicle with laser, camera frustum and cost-map surface) above tabs with the geo map and the
plan-view map, and tabs with the metric plots and the event log.
"""

from __future__ import annotations

import rerun.blueprint as rrb

from navviz.log import streams as S


def build_blueprint(follow_vehicle: bool = True) -> rrb.Blueprint:
    """The default layout; ``follow_vehicle`` makes the 3D view track ``world/vehicle``."""
    eye = rrb.EyeControls3D(tracking_entity=S.VEHICLE) if follow_vehicle else None
    camera = rrb.Spatial2DView(name="camera", origin=S.CAMERA, contents=["$origin/**"])
    instruction = rrb.Spatial2DView(name="instruction", origin="instruction")
    cost_image = rrb.Spatial2DView(name="cost map", origin="cost_map")
    world = rrb.Spatial3DView(name="world", origin=S.WORLD, eye_controls=eye)
    geo = rrb.MapView(name="map", origin="geo", zoom=17.0)
    plan = rrb.Spatial2DView(name="plan-view map", origin="map")
    metrics = rrb.TimeSeriesView(name="metrics", origin=S.METRICS)
    evaluation = rrb.TimeSeriesView(name="evaluation", origin="evaluation")
    events = rrb.TextLogView(name="events", origin=S.EVENTS)
    eval_log = rrb.TextLogView(name="evaluation log", origin="evaluation")
    worst = rrb.TextDocumentView(name="worst frames", origin=S.WORST_DOC)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(camera, rrb.Horizontal(instruction, cost_image), row_shares=[3, 2]),
            rrb.Vertical(
                world,
                rrb.Horizontal(rrb.Tabs(geo, plan), rrb.Tabs(metrics, events, evaluation, eval_log, worst)),
                row_shares=[3, 2],
            ),
            column_shares=[1, 1],
        ),
        rrb.TimePanel(state="expanded"),
        collapse_panels=False,
    )
