"""Route stage: route points, exact DTW alignment with hand pins, alignment store, instructions."""

from navviz.route.align import (
    Aligner,
    Alignment,
    AlignSettings,
    Pin,
    align,
    align_session,
    session_aligner,
    session_route_points,
    session_trajectory,
)
from navviz.route.dtw import DtwResult, dtw
from navviz.route.points import RoutePoints, route_points
from navviz.route.quality import AlignmentQuality, alignment_quality, driving_heading

__all__ = [
    "AlignSettings", "Aligner", "Alignment", "AlignmentQuality", "DtwResult", "Pin", "RoutePoints", "align",
    "align_session", "alignment_quality", "driving_heading", "dtw", "route_points", "session_aligner",
    "session_route_points", "session_trajectory",
]
