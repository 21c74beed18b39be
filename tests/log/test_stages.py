"""An export through the installed stages (geometric baseline: no trained weights needed)."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from navviz.errors import NavvizError
from navviz.log import streams as S
from navviz.log.export import export_session
from navviz.log.readback import component_values, read_rrd
from navviz.log.stages import ExportConfig
from navviz.session import Session

STAGE_STREAMS = {
    S.INSTRUCTION, S.GPS_FIX, S.ROUTE_POINT, S.ROUTE, S.DTW_LINKS, S.GEO_ROUTE, S.PATH_PROB, S.PATH_OVERLAY,
    S.PATH_MASK, S.COST_IMAGE, S.COST_MESH, S.HUMAN_FUTURE, S.PLANNED_PATH,
}


def _png(blob: list[int]) -> np.ndarray:
    return cv2.imdecode(np.frombuffer(bytes(blob), np.uint8), cv2.IMREAD_UNCHANGED)


def test_geometric_export_logs_every_stage(tmp_path: Path, tiny_session: Path) -> None:
    out = tmp_path / "geo.rrd"
    res = export_session(tiny_session, out, ExportConfig(variant="geometric", frames=(0, 6), mesh_every=2,
                                                         offset_m_rad=(1.0, 0.0, 0.0)))
    assert res.variant == "geometric" and not res.missing
    summary = read_rrd(out)
    assert STAGE_STREAMS <= summary.entities
    assert summary.rows[S.PATH_PROB]["frame"] == 6
    assert summary.rows[S.COST_MESH]["frame"] == 3  # every 2nd frame
    # the logged IOU is the IOU of the logged prediction and real-path images
    probs = dict(component_values(out, S.PATH_PROB, "EncodedImage:blob"))
    masks = dict(component_values(out, S.PATH_MASK, "EncodedImage:blob"))
    ious = dict(component_values(out, "metrics/iou", "Scalars:scalars"))
    assert ious, "no frame had a real path"
    for f, v in ious.items():
        pred = _png(probs[f][0]) > 127
        real = _png(masks[f][0])[..., 3] > 0
        assert v[0] == pytest.approx((pred & real).sum() / (pred | real).sum(), abs=1e-6)
    # the instruction was centred 1 m left of the GPS fix (the drive and its route head east: left is +y)
    gps = Session.open(tiny_session).gps_at_frames(np.arange(6))
    for f, fix in component_values(out, S.GPS_FIX, "Points3D:positions"):
        np.testing.assert_allclose(fix[0][:2], gps[f] + [0.0, 1.0], atol=0.05)


def test_unknown_variant_is_a_user_error(tmp_path: Path, tiny_session: Path) -> None:
    with pytest.raises(NavvizError, match="no_such_model"):
        export_session(tiny_session, tmp_path / "x.rrd", ExportConfig(variant="no_such_model", frames=(0, 2)))


def test_checkpoint_variant_logs_the_models_prediction(tmp_path: Path, tiny_session: Path) -> None:
    import torch

    from navviz.model import GeneratorConfig, Predictor, build_generator, save_checkpoint

    torch.set_num_threads(1)
    torch.manual_seed(0)
    g = build_generator(GeneratorConfig((32, 64), ngf=8, depth=5, dropout_blocks=1))
    g.eval()
    ckpt = save_checkpoint(tmp_path / "tiny_model.safetensors", g)
    out = tmp_path / "model.rrd"
    res = export_session(tiny_session, out, ExportConfig(variant=str(ckpt), frames=(2, 4)))
    assert res.variant == "tiny_model" and not res.missing
    # the logged probability is the model's prediction for the logged camera image and instruction
    s = Session.open(tiny_session)
    (_, inst), = [tv for tv in component_values(out, S.INSTRUCTION, "EncodedImage:blob") if tv[0] == 3]
    (_, prob), = [tv for tv in component_values(out, S.PATH_PROB, "EncodedImage:blob") if tv[0] == 3]
    instruction = cv2.cvtColor(_png(inst[0]), cv2.COLOR_BGR2RGB)
    want = Predictor.load(ckpt).predict(s.image(3), instruction)
    assert np.abs(_png(prob[0]) / 255.0 - want).max() <= 0.5 / 255 + 1e-4
