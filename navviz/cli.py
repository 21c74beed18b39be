"""The ``navviz`` console script: one entry, one subcommand per job.

Each subcommand lives in ``navviz/commands/<job>.py`` with ``register(subparsers)``;
this file lists them explicitly and turns user errors into one line and exit code 1.
"""

from __future__ import annotations

import argparse
import sys

from navviz import __version__
from navviz.commands import (
    costmap_cmds,
    evaluate_cmds,
    import_cmds,
    log_cmds,
    maps_cmds,
    model_cmds,
    route_cmds,
    session_cmds,
    sim_cmds,
)
from navviz.errors import NavvizError

COMMAND_MODULES = (session_cmds, sim_cmds, import_cmds, maps_cmds, route_cmds, log_cmds, model_cmds, costmap_cmds,
                   evaluate_cmds)


def build_parser() -> argparse.ArgumentParser:
    """The top-level parser with every subcommand registered."""
    parser = argparse.ArgumentParser(
        prog="navviz",
        description=(
            "Goal-directed navigation cost maps learned without precise localization: "
            "simulate or import logged drives, align them to a drawn route, train and "
            "evaluate the path model, build cost maps, export to Rerun."
        ),
    )
    parser.add_argument("--version", action="version", version=f"navviz {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in COMMAND_MODULES:
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; returns the process exit code."""
    args = build_parser().parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except NavvizError as exc:
        print(f"navviz {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"navviz {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
