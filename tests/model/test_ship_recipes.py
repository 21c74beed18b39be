"""The paper's recipe is a registered, trainable variant, and the retrain's drives stay in the training worlds."""

from __future__ import annotations

from navviz.model import SHIPPED, TRAINABLE_ONLY
from navviz.model.ship import ABLATION_OF, LR, PAPER_RECIPES, TRAINABLE, model_config, training_drives
from navviz.sim.layout import TEST_WORLDS, TRAIN_WORLDS, VAL_WORLDS


def test_the_papers_recipe_is_cgan_plus_l1_at_its_learning_rate() -> None:
    assert tuple(PAPER_RECIPES) == TRAINABLE_ONLY and set(TRAINABLE) == set(SHIPPED) | set(TRAINABLE_ONLY)
    cfg = model_config("paper")
    assert (cfg.gan_weight, cfg.recon_loss, cfg.lambda_l1, cfg.lr) == (1.0, "l1", 100.0, 2e-4)
    assert cfg.row_weight == ()  # uniform loss over the rows, as pix2pix
    basic = model_config("basic")
    assert (cfg.recipe, cfg.epochs, cfg.epochs_decay) == (basic.recipe, basic.epochs, basic.epochs_decay)  # same budget
    assert basic.lr == LR != cfg.lr
    l1 = model_config("l1_only")  # what l1_only is: L1 without the GAN term
    assert (l1.gan_weight, l1.recon_loss, l1.recipe) == (0.0, "l1", ABLATION_OF["l1_only"][0])
    assert model_config("paper", seed=3).seed == 3


def test_the_procedural_training_drives_never_visit_validation_or_test_worlds() -> None:
    drives = training_drives("proc-v1")
    assert len(drives) == len(TRAIN_WORLDS) and {d.layout for d in drives} == {"proc-v1"}
    worlds = {d.world_seed for d in drives}
    assert worlds <= set(TRAIN_WORLDS) and not worlds & (set(VAL_WORLDS) | set(TEST_WORLDS))
    smoke = training_drives("proc-v1", first=1, frames=60)
    assert len(smoke) == 1 and smoke[0].frames == 60
    assert "--layout" in smoke[0].command(__import__("pathlib").Path("s"))
    assert training_drives("grid-v1")[0].layout == "grid-v1"


def test_a_larger_instruction_offset_is_written_into_the_reproduce_command() -> None:
    from dataclasses import replace

    from navviz.model.ship import _command

    cfg = model_config("rand_navi")
    assert cfg.max_offset_rate == 0.15
    extra = {"layout": "proc-v1", "instruction_style": "ahead"}
    assert "--max-offset-rate" not in _command("rand_navi", cfg, extra)
    wide = replace(cfg, max_offset_rate=0.3)
    assert "--max-offset-rate 0.3" in _command("rand_navi", wide, extra)


def test_both_layouts_train_on_the_campus_and_the_procedural_drives_with_distinct_folders() -> None:
    import pytest

    from navviz.errors import NavvizError
    from navviz.model.ship import PROC_TRAIN_DRIVES, TRAIN_DRIVES, _command

    both = training_drives("both")
    assert both == TRAIN_DRIVES + PROC_TRAIN_DRIVES and len({d.name for d in both}) == len(both)
    first = training_drives("both", first=2)  # the first N of each layout
    assert [d.layout for d in first] == ["grid-v1", "grid-v1", "proc-v1", "proc-v1"]
    extra = {"layout": "both", "instruction_style": "ahead", "sessions": [d.name for d in training_drives("both", 8)]}
    cmd = _command("rand_navi", model_config("rand_navi"), extra)
    assert "--layout both --sessions-dir sessions/both --drives 8" in cmd
    with pytest.raises(NavvizError, match="unknown training layout 'moon'"):
        training_drives("moon")


def test_the_reproduce_command_names_the_weights_the_folder_and_the_drives_used() -> None:
    from navviz.model.ship import _command

    cfg = model_config("rand_navi")
    # the count of --drives is read off the drives a checkpoint used
    old = {"layout": "proc-v1", "instruction_style": "ahead", "sessions": [f"proc_train_{k}" for k in range(8)]}
    cmd = _command("rand_navi", cfg, old, "rand_navi_proc", "sessions/proc_full")
    assert cmd.startswith("python -m navviz.model.ship --only rand_navi ")
    assert "--as rand_navi_proc --layout proc-v1 --sessions-dir sessions/proc_full --drives 8" in cmd
    new = {"layout": "proc-v1", "instruction_style": "ahead", "sessions_dir": "sessions/x",
           "sessions": [f"proc_train_{k}" for k in range(12)]}
    cmd = _command("rand_navi", cfg, new)
    assert "--sessions-dir sessions/x" in cmd and "--drives" not in cmd and "--as" not in cmd
    grid = _command("basic", model_config("basic"), {"sessions": [f"train_{k}" for k in range(12)]})
    assert "--layout" not in grid and "--sessions-dir" not in grid and "--drives" not in grid
