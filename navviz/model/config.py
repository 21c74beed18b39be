"""Config dataclasses of the model stage: the generator, the discriminator, training.

Each is frozen, validated on construction, and round-trips through ``to_dict`` /
``from_dict`` so a checkpoint can carry the config that built its network (no flags are
needed to load it again).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, fields
from typing import Any, Literal, get_args

from navviz.errors import NavvizError

Recipe = Literal["basic", "rand_navi", "rand_per"]
RECIPES: tuple[str, ...] = get_args(Recipe)


class ModelConfigError(NavvizError):
    """A model, discriminator or training setting is out of range."""


def _from_dict(cls: type, raw: dict[str, Any]) -> Any:
    """Build ``cls`` from a dict, refusing unknown keys (they would be silently lost)."""
    names = {f.name for f in fields(cls)}
    unknown = sorted(set(raw) - names)
    if unknown:
        raise ModelConfigError(f"{cls.__name__}: unknown settings {unknown}")
    kwargs = {k: tuple(v) if isinstance(v, list) else v for k, v in raw.items()}
    return cls(**kwargs)


MAX_CHANNELS = 64  # input / output channels of a network
MAX_FILTERS = 512  # ngf / ndf: 512 already makes a 2.5 GB generator
MAX_INPUT_SIDE_PX = 4096  # network input sides


def _bounded_int(owner: str, name: str, value: Any, lo: int, hi: int) -> None:
    """Refuse a setting that is not an int in ``lo..hi`` (a checkpoint's metadata is untrusted:
    ``ngf=100000`` would ask torch for 40 TB)."""
    if isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi:
        raise ModelConfigError(f"{owner}.{name} must be an integer in {lo}..{hi}, got {value!r}")


@dataclass(frozen=True)
class GeneratorConfig:
    """A pix2pix UNet generator with skip connections.

    ``depth`` down blocks halve the input each, so both sides of ``input_hw`` must be
    divisible by ``2**depth``. Channels double per level from ``ngf`` up to ``ngf * 8``.
    """

    input_hw: tuple[int, int] = (256, 256)  # (H, W) pixels the image and instruction are resized to
    in_channels: int = 6  # RGB image + RGB instruction
    out_channels: int = 1  # path logit -> Tanh -> [-1, 1]
    ngf: int = 64  # filters of the outermost layer
    depth: int = 8  # number of down (and up) blocks; pix2pix unet_256 = 8
    dropout_blocks: int = 3  # decoder blocks next to the innermost one with Dropout(0.5), as pix2pix
    dropout_at_inference: bool = False  # pix2pix keeps dropout on at test time; off = deterministic

    def __post_init__(self) -> None:
        if not isinstance(self.input_hw, tuple) or len(self.input_hw) != 2:
            raise ModelConfigError(f"GeneratorConfig.input_hw must be (H, W), got {self.input_hw!r}")
        for name, value, lo, hi in (("input_hw", self.input_hw[0], 1, MAX_INPUT_SIDE_PX),
                                    ("input_hw", self.input_hw[1], 1, MAX_INPUT_SIDE_PX),
                                    ("in_channels", self.in_channels, 1, MAX_CHANNELS),
                                    ("out_channels", self.out_channels, 1, MAX_CHANNELS),
                                    ("ngf", self.ngf, 1, MAX_FILTERS), ("depth", self.depth, 2, 9),
                                    ("dropout_blocks", self.dropout_blocks, 0, 9)):
            _bounded_int("GeneratorConfig", name, value, lo, hi)
        if not isinstance(self.dropout_at_inference, bool):
            raise ModelConfigError(f"GeneratorConfig.dropout_at_inference must be true or false, got "
                                   f"{self.dropout_at_inference!r}")
        h, w = self.input_hw
        if self.depth < 2 or self.depth > 9:
            raise ModelConfigError(f"GeneratorConfig.depth must be in 2..9, got {self.depth}")
        step = 2**self.depth
        if h <= 0 or w <= 0 or h % step or w % step:
            raise ModelConfigError(
                f"GeneratorConfig.input_hw {self.input_hw}: both sides must be positive multiples of "
                f"2**depth = {step}")
        if self.ngf < 1 or self.in_channels < 1 or self.out_channels < 1:
            raise ModelConfigError("GeneratorConfig: ngf, in_channels and out_channels must be >= 1")
        if not 0 <= self.dropout_blocks <= self.depth - 2:
            raise ModelConfigError(
                f"GeneratorConfig.dropout_blocks must be in 0..depth-2 = {self.depth - 2}, got {self.dropout_blocks}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> GeneratorConfig:
        return _from_dict(cls, raw)


def unet_256(in_channels: int = 6, out_channels: int = 1) -> GeneratorConfig:
    """The pix2pix reference generator: 256x256, ngf 64, 8 down blocks, 3 dropout blocks."""
    return GeneratorConfig((256, 256), in_channels, out_channels, ngf=64, depth=8, dropout_blocks=3)


@dataclass(frozen=True)
class DiscriminatorConfig:
    """The pix2pix PatchGAN (``n_layers`` 3 = the 70x70 receptive field)."""

    in_channels: int = 7  # image (3) + instruction (3) + path (1)
    ndf: int = 64  # filters of the first layer
    n_layers: int = 3  # strided conv layers after the first

    def __post_init__(self) -> None:
        for name, value, lo, hi in (("in_channels", self.in_channels, 1, MAX_CHANNELS),
                                    ("ndf", self.ndf, 1, MAX_FILTERS), ("n_layers", self.n_layers, 1, 6)):
            _bounded_int("DiscriminatorConfig", name, value, lo, hi)
        if self.in_channels < 1 or self.ndf < 1 or not 1 <= self.n_layers <= 6:
            raise ModelConfigError(
                f"DiscriminatorConfig: need in_channels >= 1, ndf >= 1, n_layers in 1..6; got {self}")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> DiscriminatorConfig:
        return _from_dict(cls, raw)


@dataclass(frozen=True)
class TrainConfig:
    """One training run: the paper's / pix2pix's defaults unless told otherwise."""

    recipe: str = "basic"  # one of RECIPES, the paper's training variants: which inputs get a random horizontal offset
    max_offset_rate: float = 0.15  # largest random horizontal offset, as a share of the input width
    # largest random offset of the instruction along the route (vertical in the instruction: a
    # GPS error along the road shows the turn early or late), as a share of the input height;
    # 0: horizontal offsets only, as in the paper
    along_offset_rate: float = 0.0
    flip_prob: float = 0.5  # mirror a whole sample left-right with this probability (pix2pix flips by default)
    epochs: int = 100  # epochs at the initial learning rate (pix2pix n_epochs)
    epochs_decay: int = 100  # epochs over which the rate decays linearly to 0 (pix2pix n_epochs_decay)
    batch_size: int = 12
    lr: float = 2e-4
    beta1: float = 0.5
    beta2: float = 0.999
    lambda_l1: float = 100.0  # weight of the reconstruction term (pix2pix's L1 lambda)
    recon_loss: str = "l1"  # "l1": pix2pix's |G(x) - y|; "bce": BCE of (G(x)+1)/2 = sigmoid(2 z) vs the mask
    gan_weight: float = 1.0  # weight of the adversarial term; 0 = the L1-only baseline (no D is trained)
    seed: int = 0  # seeds torch, numpy and the data order
    row_weight: tuple[float, ...] = ()  # per input row weight of the reconstruction loss; () = uniform (pix2pix)
    max_steps: int = 0  # stop after this many optimizer steps in total (0 = run all epochs)

    def __post_init__(self) -> None:
        if self.recipe not in RECIPES:
            raise ModelConfigError(f"TrainConfig.recipe must be one of {RECIPES}, got {self.recipe!r}")
        if not 0.0 <= self.max_offset_rate < 0.5:
            raise ModelConfigError(f"TrainConfig.max_offset_rate must be in [0, 0.5), got {self.max_offset_rate}")
        if not 0.0 <= self.along_offset_rate < 0.5:
            raise ModelConfigError(f"TrainConfig.along_offset_rate must be in [0, 0.5), got {self.along_offset_rate}")
        if not 0.0 <= self.flip_prob <= 1.0:
            raise ModelConfigError(f"TrainConfig.flip_prob must be in [0, 1], got {self.flip_prob}")
        if self.epochs < 0 or self.epochs_decay < 0 or self.epochs + self.epochs_decay < 1:
            raise ModelConfigError("TrainConfig: epochs and epochs_decay must be >= 0 with at least one epoch")
        if self.batch_size < 1 or self.lr <= 0 or self.max_steps < 0:
            raise ModelConfigError("TrainConfig: batch_size >= 1, lr > 0 and max_steps >= 0 are required")
        if not (0 <= self.beta1 < 1 and 0 <= self.beta2 < 1):
            raise ModelConfigError("TrainConfig: Adam betas must be in [0, 1)")
        if self.recon_loss not in ("l1", "bce"):
            raise ModelConfigError(f"TrainConfig.recon_loss must be 'l1' or 'bce', got {self.recon_loss!r}")
        if any(not (w > 0) for w in self.row_weight):
            raise ModelConfigError("TrainConfig.row_weight: every row weight must be > 0")
        if self.lambda_l1 < 0 or self.gan_weight < 0 or self.lambda_l1 + self.gan_weight == 0:
            raise ModelConfigError("TrainConfig: lambda_l1 and gan_weight must be >= 0 and not both 0")

    @property
    def total_epochs(self) -> int:
        return self.epochs + self.epochs_decay

    def lr_factor(self, epoch: int) -> float:
        """pix2pix 'linear' policy: 1 for the first ``epochs``, then linearly down to ~0."""
        return 1.0 - max(0, epoch - self.epochs + 1) / float(self.epochs_decay + 1)

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_dict(cls, raw: dict[str, Any]) -> TrainConfig:
        """From ``to_dict``'s output; a checkpoint written before the field was renamed
        (``variant``, up to December 2026) loads as well."""
        raw = dict(raw)
        if "variant" in raw and "recipe" not in raw:
            raw["recipe"] = raw.pop("variant")
        return _from_dict(cls, raw)
