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
from navviz.route.instruction import (
    LEVELS,
    Instruction,
    InstructionConfig,
    InstructionRenderer,
    Offset,
    apply_offset,
    frame_instruction,
    render_instruction,
    sample_offset,
)
from navviz.route.junctions import JunctionAhead, RoadColours, find_junction_ahead
from navviz.route.points import RoutePoints, route_points
from navviz.route.quality import AlignmentQuality, alignment_quality, driving_heading
from navviz.route.store import (
    AlignmentConflict,
    alignment_history,
    current_revision,
    load_alignment,
    load_revision,
    read_alignment,
    save_alignment,
    undo_alignment,
)

__all__ = [
    "LEVELS", "AlignSettings", "Aligner", "Alignment", "AlignmentConflict", "AlignmentQuality",
    "DtwResult", "Instruction", "InstructionConfig", "InstructionRenderer", "JunctionAhead", "Offset", "Pin",
    "RoadColours", "RoutePoints", "align", "align_session", "alignment_history", "alignment_quality",
    "apply_offset", "current_revision", "driving_heading", "dtw", "find_junction_ahead", "frame_instruction", "load_alignment",
    "load_revision", "read_alignment", "render_instruction", "route_points", "sample_offset", "save_alignment",
    "session_aligner", "session_route_points", "session_trajectory", "undo_alignment",
]
