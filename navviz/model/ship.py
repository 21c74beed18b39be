"""Make the shipped models: simulate the training drives, train the five models, write weights.

    .venv/bin/python -m navviz.model.ship            # everything (skips drives already simulated)
    .venv/bin/python -m navviz.model.ship --only rand_per

Writes ``navviz/weights/<name>.safetensors`` (generator only, float16, configs inside) and
``<name>.json`` (how it was made: drives, settings, epochs, losses, wall time) for the
three variants and two baselines without the adversarial term: ``l1_only`` (L1 alone on
``rand_per`` data: an ablation, not the paper's cGAN + L1, which is the ``paper`` recipe) and ``bce_only`` (``basic``'s settings, so it isolates the GAN). The
architecture and schedule below were chosen for the UI's latency budget and for training
on a 2-core CPU in about 10-40 minutes per model; see the numbers in ``<name>.json``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import torch

from navviz.errors import NavvizError
from navviz.model import ABLATIONS, SHIPPED, WEIGHTS_DIR
from navviz.model.cache import sessions_samples
from navviz.model.checkpoint import load_networks, save_checkpoint
from navviz.model.config import DiscriminatorConfig, GeneratorConfig, TrainConfig
from navviz.model.dataset import ground_row_weight, oversample_turns
from navviz.model.train import CHECKPOINT_NAME, train
from navviz.sim.layout import TRAIN_WORLDS


@dataclass(frozen=True)
class Drive:
    """One simulated training drive (``navviz simulate`` arguments)."""

    name: str
    world_seed: int
    drive_seed: int
    frames: int | None = None  # None: the whole route
    route: str = "train"
    layout: str = "grid-v1"  # navviz.sim.layout: the legacy grid or the procedural networks

    def command(self, sessions_dir: Path) -> list[str]:
        cmd = [sys.executable, "-m", "navviz.cli", "simulate", "--world-seed", str(self.world_seed),
               "--route", self.route, "--drive-seed", str(self.drive_seed), "--out", str(sessions_dir / self.name)]
        cmd += ["--layout", self.layout] if self.layout != "grid-v1" else []
        return cmd + (["--frames", str(self.frames)] if self.frames else [])


# The test drive is world 0, drive seed 100 (the demo: world 0, seed 0; the validation drive
# sessions/val_4: world 4). train_0/1 drive the left-turn loop in world 0; train_2..7 drive
# tours with right turns and straight crossings in worlds 1-3, which the test never sees (10
# junction passes in train_0/1 were too few: the models learnt to follow the road, not the
# instruction); train_8..11 drive four more tours in worlds 5 and 6 (63 passes in all). With
# the same step budget, basic on these twelve vs the first eight (both freshly simulated), on
# val_4: dyaw 4.66 vs 5.36 deg, probes 85.7 vs 81.0 %, cover_rate 95.69 vs 95.72 %, IOU 85.09
# vs 85.30 %.
TRAIN_DRIVES = (Drive("train_0", 0, 1), Drive("train_1", 0, 2),
                Drive("train_2", 1, 3, route="train_cw"), Drive("train_3", 1, 4, route="train_fig"),
                Drive("train_4", 2, 5, route="train_zig"), Drive("train_5", 2, 6, route="train_cw"),
                Drive("train_6", 3, 7, route="train_fig"), Drive("train_7", 3, 8, route="train_zig"),
                Drive("train_8", 5, 9), Drive("train_9", 5, 10, route="train_fig"),
                Drive("train_10", 6, 11, route="train_cw"), Drive("train_11", 6, 12, route="train_zig"))
# The retrain on the procedural worlds (issue 18; not yet run, see docs/training.md): one
# planned training tour (14 decisions) in each training world, worlds disjoint from the
# validation and test worlds (navviz.sim.layout.TRAIN_WORLDS / VAL_WORLDS / TEST_WORLDS).
PROC_TRAIN_DRIVES = tuple(Drive(f"proc_train_{k}", w, 500 + k, layout="proc-v1")
                          for k, w in enumerate(TRAIN_WORLDS))
# 128x256 (depth 7), same recipe and steps, was measured on val_4 and not adopted: rand_navi
# followed 42.9 % of the probes vs 95.2 % (cover_rate 97.1 vs 95.9 %, IOU 82.3 vs 86.3 %), and
# trains 3.4x slower (68 min on 2 threads).
GENERATOR = GeneratorConfig((64, 128), ngf=16, depth=6, dropout_blocks=3)
DISCRIMINATOR = DiscriminatorConfig(in_channels=7, ndf=16, n_layers=3)  # ndf = ngf, as pix2pix (64 and 64)
FRAME_STEP = 2  # neighbouring frames at 10 Hz are near duplicates
TURN_OVERSAMPLE = 6  # turning samples count this many times (see dataset.oversample_turns)
EPOCHS, EPOCHS_DECAY = 2, 2  # epochs at the initial rate, then of linear decay: 5,428 steps
# rand_navi, the UI's default, trains 3 + 3 epochs (8,142 steps), the step budget it was given
# on the first eight drives (5 + 5 epochs, 8,580 steps). That was chosen on val_4 after both
# lengths were trained there: rand_navi at 10 epochs followed 95.2 % of the probes vs 90.5 %,
# dyaw 4.4 vs 5.7 deg, IOU 85.7 vs 85.1 %, cover_rate 94.7 vs 95.4 %; basic at 10 epochs did
# worse (probes 95.2 vs 100 %, cover_rate 94.4 vs 95.2 %), so it keeps the shorter budget.
MODEL_EPOCHS = {"rand_navi": (3, 3)}
# Every model trains with seed 0. Seeds 1 and 2 of rand_navi (--seed, same recipe) followed
# 85.7 / 81.0 % and 71.4 / 76.2 % of the val_4 / val_7 probes, seed 0 95.2 / 90.5 %: between
# draws of one recipe compliance moves by up to 5 of 21 probes, so compare recipes on more
# than one training run where the difference is a few probes.


def epochs_of(name: str) -> tuple[int, int]:
    """(epochs, epochs_decay) of shipped model ``name``."""
    return MODEL_EPOCHS.get(name, (EPOCHS, EPOCHS_DECAY))


# Deviations from pix2pix forced by training on a shared 2-core CPU in minutes, both measured
# on these drives: with L1 on binary masks the Tanh output collapses to all-background (the
# pixel-wise median; saturated Tanh then gives path pixels no gradient) and stayed there for
# 528 steps (IOU 0); the logistic loss on the same output, (tanh(z) + 1) / 2 = sigmoid(2 z),
# at lr 1e-3 reached IOU 0.66 on training frames after 120 steps.
LR = 1e-3
RECON_LOSS = "bce"
# The reconstruction loss weights rows by ground distance (dataset.ground_row_weight): 1 near,
# up to 6 at 30 m, where a turn 12-15 m ahead is only a few rows of the 64. Measured on the
# test drive's junction probes with rand_navi after 5,148 steps: 95.2 % of the instructions
# followed with the weights, 85.7 % without (at 1,716 steps, basic: 76 vs 81 %).
ROW_WEIGHT_REF_M, ROW_WEIGHT_MAX = 5.0, 6.0
# Left-right mirroring of half the samples, as pix2pix. The campus drives on the right, so a
# mirrored sample drives on the left: inside a left curve, wide through a right turn. The
# models learn both, and in curves their paths cut to the inner lane (val_4 frames 750,
# 900-910): the centre line beside the label. All five trained without it (this recipe;
# basic 1,254 s, rand_per 1,258 s, l1_only 595 s, bce_only 586 s on 1 thread, two at once;
# rand_navi 1,128 s on 2), on the validation drives val_4 / val_7, with vs without flips:
# they keep to the right lane (beside-misses basic 2.70 -> 1.83 / 1.83 -> 1.12 %, rand_navi
# 2.48 -> 2.24 / 2.61 -> 1.05 %; cover_rate up 0.1-1.7 points in 7 of the 8 pairs),
# and follow fewer instructions: probes basic 85.7 -> 85.7 / 95.2 -> 95.2 %, rand_navi 95.2
# -> 85.7 / 90.5 -> 95.2 %, rand_per 76.2 -> 71.4 / 71.4 -> 57.1 %, bce_only 81.0 -> 57.1 /
# 85.7 -> 57.1 %; dyaw basic 4.66 -> 5.49 / 3.89 -> 4.48 deg. So the flips stay. A likely
# reason (not tested): mirroring unties a junction's look from the way the drives took there,
# so only the instruction tells the way.
FLIP_PROB = 0.5


def row_weight(folders: list[Path]) -> tuple[float, ...]:
    """The row weights for the training drives' camera (all drives share one camera)."""
    from navviz.session import Session

    calib = Session.open(folders[0]).manifest.calibration
    return ground_row_weight(calib, GENERATOR.input_hw, ROW_WEIGHT_REF_M, ROW_WEIGHT_MAX)


# The ablations train a recipe's data without the adversarial term: name -> (recipe, recon loss).
ABLATION_OF = {"l1_only": ("rand_per", "l1"),  # L1 alone (pix2pix's L1 term without its GAN term)
               "bce_only": ("basic", RECON_LOSS)}  # the GAN ablation under our loss: basic minus the GAN
assert tuple(ABLATION_OF) == ABLATIONS
# The paper's own recipe, registered explicitly (trainable, not shipped until the retrain):
# pix2pix's objective cGAN + lambda L1 (lambda 100) at lr 2e-4, on basic's data, with a
# uniform loss over the rows (no ground-distance weights), at basic's step budget; so the
# deviations above are measured against the paper's objective, not only against each other.
PAPER_RECIPES = {"paper": TrainConfig(recipe="basic", gan_weight=1.0, recon_loss="l1", lambda_l1=100.0, lr=2e-4,
                                      flip_prob=FLIP_PROB, epochs=EPOCHS, epochs_decay=EPOCHS_DECAY)}
TRAINABLE = (*SHIPPED, *PAPER_RECIPES)


def model_config(name: str, epochs: int | None = None, epochs_decay: int | None = None,
                 weights: tuple[float, ...] = (), seed: int = 0) -> TrainConfig:
    """The training settings of shipped model ``name``: its own epochs (``epochs_of``) unless
    given; ``weights``: the loss's row weights; ``seed``: 0 for every shipped model."""
    own = epochs_of(name)
    if name in PAPER_RECIPES:
        from dataclasses import replace

        paper = PAPER_RECIPES[name]
        return replace(paper, epochs=paper.epochs if epochs is None else epochs,
                       epochs_decay=paper.epochs_decay if epochs_decay is None else epochs_decay, seed=seed)
    recipe, recon = ABLATION_OF.get(name, (name, RECON_LOSS))
    return TrainConfig(recipe=recipe, gan_weight=0.0 if name in ABLATION_OF else 1.0, recon_loss=recon, lr=LR,
                       flip_prob=FLIP_PROB,
                       epochs=own[0] if epochs is None else epochs,
                       epochs_decay=own[1] if epochs_decay is None else epochs_decay, row_weight=weights,
                       seed=seed)


# Training layouts: the campus grid, the procedural worlds, or both (the campus drives teach
# the instruction at grid junctions, the procedural tours roundabouts, bends and wide roads).
LAYOUT_DRIVES = {"grid-v1": (TRAIN_DRIVES,), "proc-v1": (PROC_TRAIN_DRIVES,), "both": (TRAIN_DRIVES, PROC_TRAIN_DRIVES)}
# Where ``make weights*`` keeps each layout's drives (the reproduce command names it).
LAYOUT_SESSIONS = {"grid-v1": "sessions", "proc-v1": "sessions/proc", "both": "sessions/both"}


def training_drives(layout: str = "grid-v1", first: int = 0, frames: int = 0) -> tuple[Drive, ...]:
    """The training drives of ``layout`` (only the ``first`` N of each layout's list and capped
    at ``frames`` when > 0)."""
    from dataclasses import replace

    if layout not in LAYOUT_DRIVES:
        raise NavvizError(f"unknown training layout {layout!r}: one of {', '.join(LAYOUT_DRIVES)}")
    drives = tuple(d for group in LAYOUT_DRIVES[layout] for d in (group[:first] if first > 0 else group))
    return tuple(replace(d, frames=frames) for d in drives) if frames > 0 else drives


def simulate_missing(sessions_dir: Path, drives: tuple[Drive, ...] = TRAIN_DRIVES) -> list[Path]:
    """Simulate every training drive whose folder is not there yet; returns all drive folders."""
    folders = []
    for d in drives:
        folder = sessions_dir / d.name
        if not (folder / "manifest.json").is_file():
            print(" ".join(d.command(sessions_dir)), flush=True)
            subprocess.run(d.command(sessions_dir), check=True)
        folders.append(folder)
    return folders


def ship_one(name: str, folders: list[Path], work_dir: Path, out_dir: Path, epochs: int | None = None,
             epochs_decay: int | None = None, seed: int = 0, style: str = "ahead", max_steps: int = 0,
             layout: str = "grid-v1", drive_frames: int = 0, max_offset_rate: float | None = None,
             along_offset_rate: float | None = None, as_name: str | None = None,
             sessions_dir: Path | None = None) -> Path:
    """Train shipped model ``name`` (epochs: its own, ``epochs_of``, unless given; instructions in
    ``style``; ``max_steps`` > 0 stops early, for a smoke test; ``max_offset_rate``: the largest
    random instruction offset of the ``rand_*`` recipes, as a share of the input width, instead
    of the recipe's 0.15; ``along_offset_rate``: the same along the route, as a share of the
    input height, instead of 0), then export it (as ``as_name`` when given)."""
    from dataclasses import replace

    cfg = model_config(name, epochs, epochs_decay, () if name in PAPER_RECIPES else row_weight(folders), seed)
    cfg = replace(cfg, max_steps=max_steps) if max_steps else cfg
    cfg = cfg if max_offset_rate is None else replace(cfg, max_offset_rate=max_offset_rate)
    cfg = cfg if along_offset_rate is None else replace(cfg, along_offset_rate=along_offset_rate)
    samples = oversample_turns(sessions_samples(folders, GENERATOR.input_hw, FRAME_STEP, style=style), TURN_OVERSAMPLE)
    extra = {"sessions": [f.name for f in folders], "frame_step": FRAME_STEP, "samples": len(samples),
             "turn_oversample": TURN_OVERSAMPLE, "threads": torch.get_num_threads(), "instruction_style": style,
             "layout": layout, "drive_frames": drive_frames,
             "sessions_dir": None if sessions_dir is None else str(sessions_dir)}
    res = train(samples, GENERATOR, cfg, work_dir / name, disc_cfg=DISCRIMINATOR, extra=extra)
    print(f"{name}: {res.steps} steps in {res.wall_s:.0f} s", flush=True)
    return export_one(name, work_dir, out_dir, res.epoch_losses, as_name)


def _command(name: str, cfg: TrainConfig, extra: dict, as_name: str | None = None,
             sessions_dir: str | None = None) -> str:
    """The ``ship`` command line that trains model ``name`` again the same way (written as
    ``as_name``; its drives in ``sessions_dir``, else the folder it was trained from, else the
    layout's usual one)."""
    cmd = f"python -m navviz.model.ship --only {name} --epochs {cfg.epochs} --epochs-decay {cfg.epochs_decay}"
    cmd += f" --as {as_name}" if as_name and as_name != name else ""
    cmd += f" --seed {cfg.seed}" if cfg.seed else ""
    cmd += f" --max-offset-rate {cfg.max_offset_rate:g}" if cfg.max_offset_rate != TrainConfig().max_offset_rate else ""
    cmd += f" --along-offset-rate {cfg.along_offset_rate:g}" if cfg.along_offset_rate else ""
    layout = extra.get("layout", "grid-v1")
    cmd += f" --layout {layout}" if layout != "grid-v1" else ""
    folder = sessions_dir or extra.get("sessions_dir") or LAYOUT_SESSIONS[layout]
    cmd += f" --sessions-dir {folder}" if folder != LAYOUT_SESSIONS["grid-v1"] else ""
    drives = len(extra.get("sessions", ())) // len(LAYOUT_DRIVES[layout])  # the first N of each layout's list
    cmd += f" --drives {drives}" if 0 < drives < min(map(len, LAYOUT_DRIVES[layout])) else ""
    cmd += f" --style {extra['instruction_style']}" if extra.get("instruction_style", "ahead") != "ahead" else ""
    return cmd + (f" --drive-frames {extra['drive_frames']}" if extra.get("drive_frames") else "")


def export_one(name: str, work_dir: Path, out_dir: Path, epoch_losses: list | None = None,
               as_name: str | None = None, sessions_dir: str | None = None) -> Path:
    """Write the generator of ``<work_dir>/<name>/checkpoint.safetensors`` as float16 weights +
    json, named ``as_name`` (default ``name``); ``sessions_dir``: where its drives are, for the
    reproduce command, when the checkpoint does not say."""
    out_name = as_name or name
    gen, _, info = load_networks(work_dir / name / CHECKPOINT_NAME)
    cfg = info.train
    if cfg is None:
        raise NavvizError(f"{work_dir / name / CHECKPOINT_NAME}: a training checkpoint without its train config")
    prov = {"model": out_name, "recipe_model": name, "train_config": cfg.to_dict(), "generator_config": info.generator.to_dict(),
            "discriminator_config": info.discriminator.to_dict() if info.discriminator else None,
            "drives": [d.__dict__ for d in training_drives(info.extra.get("layout", "grid-v1"), 0,
                                                           int(info.extra.get("drive_frames") or 0))
                       if d.name in info.extra.get("sessions", [d.name])], "frame_step": FRAME_STEP,
            "instruction_style": info.extra.get("instruction_style", "ahead"),
            "layout": info.extra.get("layout", "grid-v1"),
            "turn_oversample": info.extra.get("turn_oversample", 1),
            "samples": info.extra.get("samples"), "epochs_done": info.epoch, "epochs_planned": cfg.total_epochs,
            "steps": info.step, "train_wall_s": round(float(info.extra.get("wall_s", 0.0)), 1),
            "epoch_losses": epoch_losses or info.extra.get("epoch_losses"),
            "torch": torch.__version__, "threads": info.extra.get("threads", torch.get_num_threads()),
            "machine": f"{platform.machine()} x{os.cpu_count()}", "command": _command(name, cfg, info.extra, out_name, sessions_dir)}
    path = save_checkpoint(out_dir / f"{out_name}.safetensors", gen, train=cfg, epoch=info.epoch, step=info.step,
                           extra=prov, half=True)
    (out_dir / f"{out_name}.json").write_text(json.dumps(prov, indent=1) + "\n")
    print(f"{out_name}: epoch {info.epoch}/{cfg.total_epochs}, step {info.step} -> {path}", flush=True)
    return path


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description="Simulate the training drives and train the shipped models.")
    ap.add_argument("--sessions-dir", default=None,
                    help="where the training drives are (or go); default: the layout's "
                         f"({', '.join(f'{k} {v}' for k, v in LAYOUT_SESSIONS.items())})")
    ap.add_argument("--work-dir", default="artifacts/ship", help="full checkpoints (not shipped)")
    ap.add_argument("--out", default=str(WEIGHTS_DIR), help="where the shipped weights go")
    ap.add_argument("--only", nargs="+", choices=TRAINABLE, default=list(SHIPPED),
                    help="models to train (default: the shipped five; 'paper' = cGAN + 100 L1 at lr 2e-4)")
    ap.add_argument("--layout", choices=tuple(LAYOUT_DRIVES), default="grid-v1",
                    help="training worlds: grid-v1 (the shipped weights' drives), proc-v1 (the procedural "
                    "training worlds, PROC_TRAIN_DRIVES) or both (the two lists, in one --sessions-dir)")
    ap.add_argument("--style", choices=("ahead", "whole"), default="ahead",
                    help="instruction style of the training samples (shipped weights: ahead)")
    ap.add_argument("--max-steps", type=int, default=0, help="stop each training after this many steps (smoke test)")
    ap.add_argument("--drives", type=int, default=0,
                    help="use only the first N training drives of each layout (0: all)")
    ap.add_argument("--drive-frames", type=int, default=0, help="cap every training drive at F frames (smoke test)")
    ap.add_argument("--jobs", type=int, default=1, help="train this many models at once (one process each)")
    ap.add_argument("--threads", type=int, default=0, help="torch threads per training (0: torch's default)")
    ap.add_argument("--epochs", type=int, default=None,
                    help=f"epochs at the initial rate, for every model (default: each model's own: {EPOCHS}, "
                         f"rand_navi {MODEL_EPOCHS['rand_navi'][0]})")
    ap.add_argument("--epochs-decay", type=int, default=None,
                    help=f"epochs of linear decay, for every model (default: each model's own: {EPOCHS_DECAY}, "
                         f"rand_navi {MODEL_EPOCHS['rand_navi'][1]})")
    ap.add_argument("--seed", type=int, default=0,
                    help="training seed (data order, offsets, flips, init, dropout); the shipped models use 0. "
                         "Another seed retrains the same recipe: the spread between seeds is the training noise")
    ap.add_argument("--max-offset-rate", type=float, default=None, metavar="R",
                    help="largest random instruction offset of the rand_* recipes, as a share of the input width "
                         "(default: the recipe's 0.15)")
    ap.add_argument("--along-offset-rate", type=float, default=None, metavar="A",
                    help="largest random instruction offset of the rand_* recipes along the route (vertical), "
                         "as a share of the input height (default 0: horizontal offsets only, as in the paper)")
    ap.add_argument("--export-only", action="store_true",
                    help="no training: export the checkpoints already in --work-dir")
    ap.add_argument("--as", dest="as_name", default=None, metavar="NAME",
                    help="write the weights as NAME.safetensors (one --only model; e.g. rand_navi_proc, "
                         "rand_navi's recipe on the procedural worlds)")
    args = ap.parse_args(argv)
    if args.as_name and len(args.only) != 1:
        ap.error("--as names the weights of one model: give one --only")
    if args.export_only:
        for name in args.only:
            export_one(name, Path(args.work_dir), Path(args.out), None, args.as_name, args.sessions_dir)
        return 0
    args.sessions_dir = args.sessions_dir or LAYOUT_SESSIONS[args.layout]
    if args.threads:
        torch.set_num_threads(args.threads)
    folders = simulate_missing(Path(args.sessions_dir), training_drives(args.layout, args.drives, args.drive_frames))
    for f in folders:  # build the sample caches once, before any parallel training reads them
        sessions_samples([f], GENERATOR.input_hw, FRAME_STEP, style=args.style)
    if args.jobs > 1 and len(args.only) > 1:
        return _parallel(args)
    for name in args.only:
        ship_one(name, folders, Path(args.work_dir), Path(args.out), args.epochs, args.epochs_decay, args.seed,
                 args.style, args.max_steps, args.layout, args.drive_frames, args.max_offset_rate,
                 args.along_offset_rate, args.as_name, Path(args.sessions_dir))
    return 0


def _parallel(args: argparse.Namespace) -> int:
    """Run one ``--only NAME`` process per model, at most ``--jobs`` at a time."""
    pending, running = list(args.only), list[tuple[str, subprocess.Popen]]()
    while pending or running:
        while pending and len(running) < args.jobs:
            name = pending.pop(0)
            cmd = [sys.executable, "-m", "navviz.model.ship", "--only", name, "--sessions-dir", args.sessions_dir,
                   "--work-dir", args.work_dir, "--out", args.out, "--threads", str(args.threads or 1)]
            cmd += [] if args.epochs is None else ["--epochs", str(args.epochs)]
            cmd += [] if args.epochs_decay is None else ["--epochs-decay", str(args.epochs_decay)]
            cmd += ["--seed", str(args.seed)] if args.seed else []
            cmd += [] if args.max_offset_rate is None else ["--max-offset-rate", str(args.max_offset_rate)]
            cmd += [] if args.along_offset_rate is None else ["--along-offset-rate", str(args.along_offset_rate)]
            cmd += ["--layout", args.layout, "--style", args.style, "--max-steps", str(args.max_steps),
                    "--drives", str(args.drives), "--drive-frames", str(args.drive_frames)]
            running.append((name, subprocess.Popen(cmd)))
        time.sleep(2.0)
        for name, proc in list(running):
            if proc.poll() is not None:
                running.remove((name, proc))
                if proc.returncode:
                    print(f"{name}: training failed (exit {proc.returncode})", file=sys.stderr)
                    return proc.returncode
    return 0


if __name__ == "__main__":
    sys.exit(main())
