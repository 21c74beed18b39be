"""The paper's reported figures (Tables I-III), the reference rows of every report."""

from __future__ import annotations

VARIANTS = ("basic", "rand_navi", "rand_per")
LEVELS = ("minor", "moderate", "hard")

# Table I: (IOU %, cover_rate %, dyaw deg) with the instruction at the precise pose.
TABLE_I: dict[str, tuple[float, float, float]] = {
    "basic": (60.57, 98.85, 8.91),
    "rand_navi": (61.29, 98.72, 10.75),
    "rand_per": (54.56, 96.31, 8.94),
}

# Table II: the same at the three localization-error levels.
TABLE_II: dict[str, dict[str, tuple[float, float, float]]] = {
    "basic": {"minor": (58.81, 99.08, 9.26), "moderate": (57.78, 99.11, 9.86), "hard": (56.10, 98.48, 11.52)},
    "rand_navi": {"minor": (61.48, 98.83, 10.34), "moderate": (64.90, 99.22, 10.27), "hard": (65.65, 99.43, 9.72)},
    "rand_per": {"minor": (55.20, 96.35, 8.82), "moderate": (54.74, 95.82, 8.91), "hard": (55.79, 96.23, 9.42)},
}

# Table III: trajectory NLL of the human drive over the next 5 m / 10 m.
TABLE_III: dict[str, dict[str, float]] = {
    "basic": {"5m": 0.178, "10m": 0.476},
    "rand_navi": {"5m": 0.208, "10m": 0.514},
    "rand_per": {"5m": 0.192, "10m": 0.384},
}
