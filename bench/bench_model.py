"""Latency of the path predictor beside the raw pix2pix ``unet_256`` forward, same run.

    .venv/bin/python bench/bench_model.py [--repeats 30] [--threads 2] [--candidates]

Prints the median milliseconds of ``Predictor.predict`` (camera 314x648 + 256x256
instruction in, probability at 314x648 out: resizing included) for the shipped models (or,
with ``--candidates``, for untrained candidate architectures), of the bare generator
forward, and the ratio to the reference ``unet_256`` forward (256x256, batch 1) measured in
the same process, so the numbers compare across machines.
"""

from __future__ import annotations

import argparse

import numpy as np
import torch
from timing import median_ms  # noqa: E402 - bench/ is on sys.path when run as a script

from navviz.model import (
    SHIPPED,
    CheckpointError,
    GeneratorConfig,
    Predictor,
    build_generator,
    shipped_weights,
    unet_256,
)

CANDIDATES = [((128, 256), 32, 7), ((128, 256), 24, 7), ((128, 256), 16, 7), ((128, 256), 16, 6),
              ((64, 128), 32, 6), ((64, 128), 16, 6)]



def reference_ms(repeats: int) -> float:
    """The raw pix2pix unet_256 forward (6 -> 1 channels), 256x256, batch 1, eval mode."""
    g = build_generator(unet_256()).eval()
    x = torch.randn(1, 6, 256, 256)
    with torch.inference_mode():
        return median_ms(lambda: g(x), repeats)


def predictors(candidates: bool) -> list[tuple[str, Predictor]]:
    if candidates:
        return [(f"ngf{ngf} depth{d} {hw[0]}x{hw[1]}",
                 Predictor(build_generator(GeneratorConfig(hw, ngf=ngf, depth=d, dropout_blocks=min(3, d - 2)))))
                for hw, ngf, d in CANDIDATES]
    out = []
    for v in SHIPPED:
        try:
            out.append((v, Predictor.load(shipped_weights(v))))
        except CheckpointError as exc:
            print(f"skip {v}: {exc}")
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=30)
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--candidates", action="store_true", help="time untrained candidate architectures")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    image = rng.integers(0, 255, (314, 648, 3), dtype=np.uint8)
    instruction = rng.integers(0, 255, (256, 256, 3), dtype=np.uint8)
    ref = reference_ms(args.repeats)
    print(f"torch threads {args.threads}; reference pix2pix unet_256 forward 256x256 b1: {ref:.1f} ms")
    print(f"{'model':28s} {'predict ms':>10s} {'forward ms':>10s} {'ratio':>7s} {'MB fp16':>8s}")
    for name, p in predictors(args.candidates):
        x = torch.randn(1, 6, *p.input_hw).numpy()
        t_pred = median_ms(lambda p=p: p.predict(image, instruction), args.repeats)
        t_fwd = median_ms(lambda p=p, x=x: p.forward(x), args.repeats)
        mb = sum(t.numel() for t in p.generator.state_dict().values()) * 2 / 1e6
        print(f"{name:28s} {t_pred:10.1f} {t_fwd:10.1f} {t_pred / ref:7.3f} {mb:8.1f}")
    print("ratio = predict / reference forward, same process")


if __name__ == "__main__":
    main()
