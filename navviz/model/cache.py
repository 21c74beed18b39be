"""Build the training samples of a session once and keep them in a cache folder.

For every ``frame_step``-th frame: the camera image, the instruction rendered at the
precise pose (``navviz.route.frame_instruction(..., source="pose")`` on the session's
saved DTW alignment) and the weak path mask (``navviz.labels.weak_label``), all resized to
the network input size. Rendering is the slow part, so the result is written as three
``.npy`` files under ``<cache_dir>/<session name>-<key>/`` and memory-mapped on later runs.
The key hashes everything the samples depend on (the manifest, the alignment revision,
the instruction and label settings, the size, the step), so a changed alignment or
setting builds a fresh cache instead of training on stale labels.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from collections.abc import Sequence
from pathlib import Path

import numpy as np
from tqdm import tqdm

from navviz.model.dataset import SampleArrays
from navviz.model.preprocess import resize_mask, resize_rgb

CACHE_VERSION = 1
_FILES = ("images.npy", "instructions.npy", "masks.npy")


def default_cache_dir() -> Path:
    """``$NAVVIZ_CACHE`` or ``~/.cache/navviz``, then ``datasets/``."""
    root = os.environ.get("NAVVIZ_CACHE") or Path.home() / ".cache" / "navviz"
    return Path(root) / "datasets"


def _settings(style: str = "ahead"):
    """The instruction (of ``style``) and label settings (defaults of their stages) and the functions."""
    from navviz.labels import LabelConfig, weak_label
    from navviz.route import InstructionConfig, frame_instruction, load_alignment

    return InstructionConfig(style=style), LabelConfig(), frame_instruction, weak_label, load_alignment


def _renderer(session, alignment, ins_cfg):
    """The route stage's per-session instruction renderer (one map/route setup for all frames)."""
    from navviz.route.instruction import InstructionRenderer

    return InstructionRenderer.for_session(session, alignment.settings, ins_cfg)


def cache_key(folder: Path, input_hw: tuple[int, int], frame_step: int, revision: int,
              settings_repr: str) -> str:
    """A short hash of what the samples of ``folder`` depend on."""
    manifest = (folder / "manifest.json").read_bytes()
    blob = json.dumps([CACHE_VERSION, hashlib.sha1(manifest).hexdigest(), str(folder.resolve()),
                       list(input_hw), frame_step, revision, settings_repr])
    return hashlib.sha1(blob.encode()).hexdigest()[:16]


def build_session_samples(folder: Path | str, input_hw: tuple[int, int], frame_step: int = 1,
                          progress: bool = True, style: str = "ahead") -> tuple[SampleArrays, int]:
    """Render the samples of one session (instructions in ``style``); returns them and the
    alignment revision used."""
    from navviz.session import Session

    ins_cfg, lab_cfg, frame_instruction, weak_label, load_alignment = _settings(style)
    session = Session.open(folder)
    alignment, revision = load_alignment(Path(folder), save=True)
    frames = range(0, session.num_frames, frame_step)
    h, w = input_hw
    images = np.empty((len(frames), h, w, 3), np.uint8)
    instructions = np.empty_like(images)
    masks = np.empty((len(frames), h, w), np.uint8)
    renderer = _renderer(session, alignment, ins_cfg)
    bar = tqdm(frames, desc=f"samples {Path(folder).name}", unit="frame", disable=not progress)
    for k, i in enumerate(bar):
        images[k] = resize_rgb(session.image(i), input_hw)
        ins = frame_instruction(session, alignment, i, config=ins_cfg, source="pose", renderer=renderer)
        instructions[k] = resize_rgb(ins.image, input_hw)
        masks[k] = resize_mask(weak_label(session, i, config=lab_cfg).path_mask, input_hw)
    return SampleArrays(images, instructions, masks), revision


def _save(samples: SampleArrays, target: Path) -> None:
    """Write the three arrays to a temporary folder, then rename it into place."""
    target.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=target.name + ".", dir=target.parent))
    for name, arr in zip(_FILES, (samples.images, samples.instructions, samples.masks)):
        np.save(tmp / name, arr)
    try:
        tmp.rename(target)
    except OSError:  # someone else finished the same cache first
        shutil.rmtree(tmp, ignore_errors=True)


def _load(target: Path) -> SampleArrays | None:
    if not all((target / n).is_file() for n in _FILES):
        return None
    arrays = [np.load(target / n, mmap_mode="r", allow_pickle=False) for n in _FILES]
    return SampleArrays(*arrays)


def session_samples(folder: Path | str, input_hw: tuple[int, int], frame_step: int = 1,
                    cache_dir: Path | None = None, progress: bool = True, style: str = "ahead") -> SampleArrays:
    """The samples of one session, from the cache when it is current, else built and cached."""
    folder = Path(folder)
    from navviz.session import Session

    Session.open(folder)  # a clear SessionError before anything else
    ins_cfg, lab_cfg, _, _, load_alignment = _settings(style)
    _, revision = load_alignment(folder, save=True)
    key = cache_key(folder, input_hw, frame_step, revision, repr((ins_cfg, lab_cfg)))
    target = (cache_dir or default_cache_dir()) / f"{folder.name}-{key}"
    cached = _load(target)
    if cached is not None:
        return cached
    samples, _ = build_session_samples(folder, input_hw, frame_step, progress, style)
    _save(samples, target)
    return _load(target) or samples


def sessions_samples(folders: Sequence[Path | str], input_hw: tuple[int, int], frame_step: int = 1,
                     cache_dir: Path | None = None, progress: bool = True, style: str = "ahead") -> SampleArrays:
    """The samples of several sessions joined (each cached on its own)."""
    return SampleArrays.concat([session_samples(f, input_hw, frame_step, cache_dir, progress, style)
                                for f in folders])
