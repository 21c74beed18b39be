"""``navviz train`` and ``navviz dataset``: build the training samples, train a variant."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from navviz.model.config import RECIPES, DiscriminatorConfig, GeneratorConfig, TrainConfig

# the shipped architecture: light enough for the UI's 50 ms budget on a 2-core CPU
DEFAULT_INPUT_HW = (64, 128)
DEFAULT_NGF = 16
DEFAULT_DEPTH = 6


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("train", help="train the path cGAN on sessions (torchrun-ready)",
                       description="Train the pix2pix-style path generator on the sessions' (image, instruction, "
                       "weak path) samples. Under `torchrun --nproc-per-node N` the same command trains with "
                       "DistributedDataParallel (gloo on CPU, nccl on GPU).")
    p.add_argument("--recipe", "--variant", dest="recipe", choices=RECIPES, default="basic",
                   help="training recipe, the paper's variants: which inputs get random offsets (--variant: the old name)")
    p.add_argument("--sessions", nargs="+", required=True, metavar="FOLDER", help="training session folders")
    p.add_argument("--out", required=True, help="output folder (checkpoint.safetensors, generator.safetensors)")
    _add_sample_args(p)
    p.add_argument("--epochs", type=int, default=100, help="epochs at the initial learning rate")
    p.add_argument("--epochs-decay", type=int, default=100, help="epochs of linear decay to 0")
    p.add_argument("--batch-size", type=int, default=12, help="global batch size")
    p.add_argument("--lr", type=float, default=2e-4)
    p.add_argument("--lambda-l1", type=float, default=100.0)
    p.add_argument("--gan-weight", type=float, default=1.0, help="0 trains the L1-only baseline")
    p.add_argument("--recon-loss", choices=("l1", "bce"), default="l1",
                   help="reconstruction term: pix2pix's L1, or BCE on (G+1)/2 (does not collapse on binary masks)")
    p.add_argument("--l1-only", action="store_true", help="same as --gan-weight 0")
    p.add_argument("--max-offset-rate", type=float, default=0.15, help="largest random offset / input width")
    p.add_argument("--along-offset-rate", type=float, default=0.0,
                   help="largest random instruction offset along the route (vertical) / input height (0: off)")
    p.add_argument("--flip-prob", type=float, default=0.5, help="probability of mirroring a sample left-right")
    p.add_argument("--max-steps", type=int, default=0, help="stop after this many steps (0: all epochs)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--ngf", type=int, default=DEFAULT_NGF, help="generator filters of the outermost layer")
    p.add_argument("--depth", type=int, default=DEFAULT_DEPTH, help="generator down blocks")
    p.add_argument("--ndf", type=int, default=16, help="PatchGAN filters of the first layer")
    p.add_argument("--n-layers", type=int, default=3, help="PatchGAN strided layers (3 = 70x70 patches)")
    p.add_argument("--dropout-blocks", type=int, default=None, help="decoder blocks with dropout (default min(3, depth-2))")
    p.add_argument("--resume", help="continue from this checkpoint.safetensors")
    p.add_argument("--save-every-rank", action="store_true", help="under torchrun: every rank writes rank<r>.safetensors")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.set_defaults(func=run_train)

    p = sub.add_parser("dataset", help="build (and cache) the training samples of sessions",
                       description="Render the instructions and weak labels of every frame at the network size "
                       "and cache them, so training epochs do not re-render.")
    p.add_argument("--sessions", nargs="+", required=True, metavar="FOLDER")
    _add_sample_args(p)
    p.set_defaults(func=run_dataset)


def _add_sample_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--input-hw", type=int, nargs=2, default=list(DEFAULT_INPUT_HW), metavar=("H", "W"),
                   help="network input size")
    p.add_argument("--frame-step", type=int, default=1, help="use every K-th frame")
    p.add_argument("--cache-dir", help="sample cache folder (default $NAVVIZ_CACHE or ~/.cache/navviz)")


def _samples(args: argparse.Namespace, progress: bool):
    from navviz.model.cache import sessions_samples

    cache = Path(args.cache_dir) / "datasets" if args.cache_dir else None
    return sessions_samples(args.sessions, tuple(args.input_hw), args.frame_step, cache, progress)


def run_dataset(args: argparse.Namespace) -> int:
    s = _samples(args, True)
    share = float(s.masks.mean())
    print(f"{len(s)} samples at {s.input_hw[0]}x{s.input_hw[1]}, {100 * share:.1f} % path pixels")
    return 0


def run_train(args: argparse.Namespace) -> int:
    from navviz.model.train import dist_env, train

    gen = GeneratorConfig(tuple(args.input_hw), ngf=args.ngf, depth=args.depth,
                          dropout_blocks=min(3, args.depth - 2) if args.dropout_blocks is None else args.dropout_blocks)
    disc = DiscriminatorConfig(in_channels=gen.in_channels + gen.out_channels, ndf=args.ndf, n_layers=args.n_layers)
    cfg = TrainConfig(recipe=args.recipe, max_offset_rate=args.max_offset_rate, along_offset_rate=args.along_offset_rate,
                      flip_prob=args.flip_prob, epochs=args.epochs,
                      epochs_decay=args.epochs_decay, batch_size=args.batch_size, lr=args.lr,
                      lambda_l1=args.lambda_l1, recon_loss=args.recon_loss, gan_weight=0.0 if args.l1_only else args.gan_weight,
                      seed=args.seed, max_steps=args.max_steps)
    rank, _ = dist_env()
    samples = _samples(args, not args.quiet and rank == 0)
    extra = {"sessions": [Path(s).name for s in args.sessions], "frame_step": args.frame_step,
             "samples": len(samples)}
    res = train(samples, gen, cfg, args.out, disc_cfg=disc, resume=args.resume, progress=not args.quiet,
                save_every_rank=args.save_every_rank, extra=extra)
    if rank == 0:
        last = res.epoch_losses[-1] if res.epoch_losses else {}
        print(json.dumps({"generator": str(res.generator), "epochs": res.epochs, "steps": res.steps,
                          "wall_s": round(res.wall_s, 1), "losses": last}))
    return 0
