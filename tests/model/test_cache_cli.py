"""Samples from a real (tiny) session: content, caching, invalidation; `navviz train` end to end."""

from __future__ import annotations

import json

import numpy as np

from navviz.cli import main
from navviz.labels import weak_label
from navviz.model import Predictor, read_info
from navviz.model.cache import session_samples
from navviz.model.preprocess import resize_mask, resize_rgb
from navviz.route import frame_instruction, load_alignment, save_alignment
from navviz.session import Session


def test_samples_match_the_stages_and_are_cached(tiny_session, tmp_path):
    cache = tmp_path / "cache"
    s = session_samples(tiny_session, (32, 64), frame_step=3, cache_dir=cache, progress=False)
    session = Session.open(tiny_session)
    alignment, revision = load_alignment(tiny_session)
    assert len(s) == len(range(0, session.num_frames, 3))
    k, frame = 2, 6
    assert np.array_equal(s.images[k], resize_rgb(session.image(frame), (32, 64)))
    assert np.array_equal(s.masks[k], resize_mask(weak_label(session, frame).path_mask, (32, 64)))
    ins = frame_instruction(session, alignment, frame, source="pose").image
    assert np.array_equal(s.instructions[k], resize_rgb(ins, (32, 64)))
    (folder,) = list(cache.iterdir())
    again = session_samples(tiny_session, (32, 64), frame_step=3, cache_dir=cache, progress=False)
    assert isinstance(again.images, np.memmap) and list(cache.iterdir()) == [folder]
    # a new alignment revision must not reuse the old samples
    save_alignment(tiny_session, alignment, revision)
    session_samples(tiny_session, (32, 64), frame_step=3, cache_dir=cache, progress=False)
    assert len(list(cache.iterdir())) == 2


def test_train_command_writes_a_loadable_generator(tiny_session, tmp_path, capsys):
    out = tmp_path / "run"
    rc = main(["train", "--recipe", "rand_navi", "--sessions", str(tiny_session), "--out", str(out),
               "--input-hw", "32", "64", "--depth", "5", "--ngf", "4", "--ndf", "4", "--n-layers", "2",
               "--epochs", "1", "--epochs-decay", "1", "--batch-size", "4", "--cache-dir", str(tmp_path / "c"),
               "--quiet"])
    assert rc == 0
    summary = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert summary["epochs"] == 2 and summary["steps"] == 10
    info = read_info(out / "checkpoint.safetensors")
    assert info.train.recipe == "rand_navi" and info.extra["sessions"] == ["tiny"]
    session = Session.open(tiny_session)
    prob = Predictor.load(out / "generator.safetensors").predict(session.image(0), np.zeros((64, 64, 3), np.uint8))
    assert prob.shape == session.manifest.calibration.image_hw


def test_train_command_reports_a_missing_session(tmp_path, capsys):
    rc = main(["train", "--sessions", str(tmp_path / "nope"), "--out", str(tmp_path / "o"), "--quiet"])
    assert rc == 1 and "nope" in capsys.readouterr().err
