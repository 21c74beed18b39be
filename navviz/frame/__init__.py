"""One per-frame pipeline: instruction -> prediction -> path region -> cost map -> plan -> metrics.

``FrameStages.open(session)`` loads a session's stages once; ``run_frame(stages, frame,
probe)`` runs one frame for one ``Probe`` and returns ``FrameProducts``. The web tool, the
evaluation, the Rerun export and the ``costmap`` command all call it. Sits above costmap
(and reads ``navviz.evaluate.metrics``, a leaf module of pure metric functions) and below
evaluate, log and ui.
"""

from navviz.frame.predictors import (
    BASELINES,
    BLANK,
    BOUNDS,
    GEOMETRIC,
    ORACLES,
    WEAK_LABEL,
    Predictors,
    baseline_of,
    is_baseline,
)
from navviz.frame.run import (
    METRICS,
    NLL_DISTANCES_M,
    STAGES,
    FrameInputs,
    FramePath,
    FrameProducts,
    Probe,
    ProbeError,
    frame_inputs,
    frame_instruction_of,
    frame_metrics,
    predict_paths,
    run_frame,
)
from navviz.frame.score import score_drive
from navviz.frame.stages import FrameCache, FrameStages

__all__ = [
    "BASELINES", "BLANK", "BOUNDS", "GEOMETRIC", "METRICS", "NLL_DISTANCES_M", "ORACLES", "STAGES", "WEAK_LABEL", "FrameCache",
    "FrameInputs", "FramePath", "FrameProducts", "FrameStages", "Predictors", "Probe", "ProbeError", "frame_inputs",
    "frame_instruction_of", "frame_metrics", "baseline_of", "is_baseline", "predict_paths", "run_frame", "score_drive",
]
