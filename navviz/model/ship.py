"""Make the shipped models: simulate the training drives, train the four models, write weights.

    .venv/bin/python -m navviz.model.ship            # everything (skips drives already simulated)
    .venv/bin/python -m navviz.model.ship --only rand_per

Writes ``navviz/weights/<name>.safetensors`` (generator only, float16, configs inside) and
``<name>.json`` (how it was made: drives, settings, epochs, losses, wall time) for the
three variants and the L1-only baseline (``rand_per`` data, no adversarial term). The
architecture and schedule below were chosen for the UI's latency budget and for training
on a 2-core CPU in about 10-15 minutes per model; see the numbers in ``<name>.json``.
"""

from __future__ import annotations

import argparse
import json
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import torch

from navviz.model import SHIPPED, WEIGHTS_DIR
from navviz.model.cache import sessions_samples
from navviz.model.checkpoint import load_networks, save_checkpoint
from navviz.model.config import DiscriminatorConfig, GeneratorConfig, TrainConfig
from navviz.model.train import train


@dataclass(frozen=True)
class Drive:
    """One simulated training drive (``navviz simulate`` arguments)."""

    name: str
    world_seed: int
    drive_seed: int
    frames: int

    def command(self, sessions_dir: Path) -> list[str]:
        return [sys.executable, "-m", "navviz.cli", "simulate", "--world-seed", str(self.world_seed),
                "--route", "train", "--drive-seed", str(self.drive_seed), "--frames", str(self.frames),
                "--out", str(sessions_dir / self.name)]


TRAIN_DRIVES = (Drive("train_0", 1, 10, 1500), Drive("train_1", 2, 11, 1500))
GENERATOR = GeneratorConfig((64, 128), ngf=16, depth=6, dropout_blocks=3)
DISCRIMINATOR = DiscriminatorConfig(in_channels=7, ndf=16, n_layers=3)  # ndf = ngf, as pix2pix (64 and 64)
FRAME_STEP = 2  # neighbouring frames at 10 Hz are near duplicates
EPOCHS, EPOCHS_DECAY = 6, 6


def model_config(name: str) -> TrainConfig:
    """The training settings of shipped model ``name``."""
    if name == "l1_only":
        return TrainConfig(variant="rand_per", gan_weight=0.0, epochs=EPOCHS, epochs_decay=EPOCHS_DECAY)
    return TrainConfig(variant=name, epochs=EPOCHS, epochs_decay=EPOCHS_DECAY)


def simulate_missing(sessions_dir: Path) -> list[Path]:
    """Simulate every training drive whose folder is not there yet; returns all drive folders."""
    folders = []
    for d in TRAIN_DRIVES:
        folder = sessions_dir / d.name
        if not (folder / "manifest.json").is_file():
            print(" ".join(d.command(sessions_dir)), flush=True)
            subprocess.run(d.command(sessions_dir), check=True)
        folders.append(folder)
    return folders


def ship_one(name: str, folders: list[Path], work_dir: Path, out_dir: Path) -> Path:
    """Train shipped model ``name`` and write its float16 weights and provenance json."""
    cfg = model_config(name)
    samples = sessions_samples(folders, GENERATOR.input_hw, FRAME_STEP)
    t0 = time.perf_counter()
    res = train(samples, GENERATOR, cfg, work_dir / name, disc_cfg=DISCRIMINATOR,
                extra={"sessions": [f.name for f in folders], "frame_step": FRAME_STEP, "samples": len(samples)})
    wall = time.perf_counter() - t0
    gen, _, info = load_networks(res.generator)
    prov = {"model": name, "train_config": cfg.to_dict(), "generator_config": GENERATOR.to_dict(),
            "discriminator_config": DISCRIMINATOR.to_dict() if cfg.gan_weight > 0 else None,
            "drives": [d.__dict__ for d in TRAIN_DRIVES], "frame_step": FRAME_STEP, "samples": len(samples),
            "epochs": res.epochs, "steps": res.steps, "train_wall_s": round(wall, 1),
            "epoch_losses": res.epoch_losses, "torch": torch.__version__, "threads": torch.get_num_threads(),
            "machine": platform.processor() or platform.machine(),
            "command": "python -m navviz.model.ship"}
    path = save_checkpoint(out_dir / f"{name}.safetensors", gen, train=cfg, epoch=info.epoch, step=info.step,
                           extra=prov, half=True)
    (out_dir / f"{name}.json").write_text(json.dumps(prov, indent=1) + "\n")
    print(f"{name}: {res.steps} steps in {wall:.0f} s -> {path}", flush=True)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Simulate the training drives and train the shipped models.")
    ap.add_argument("--sessions-dir", default="sessions", help="where the training drives are (or go)")
    ap.add_argument("--work-dir", default="artifacts/ship", help="full checkpoints (not shipped)")
    ap.add_argument("--out", default=str(WEIGHTS_DIR), help="where the shipped weights go")
    ap.add_argument("--only", nargs="+", choices=SHIPPED, default=list(SHIPPED))
    args = ap.parse_args(argv)
    folders = simulate_missing(Path(args.sessions_dir))
    for name in args.only:
        ship_one(name, folders, Path(args.work_dir), Path(args.out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
