"""The ``navviz`` console script: one entry, one subcommand per job.

Each subcommand lives in ``navviz/commands/<job>.py`` with ``register(subparsers)``;
this file lists them explicitly and turns user errors into one line and exit code 1.
"""

from __future__ import annotations

import argparse
import os
import sys

from navviz import __version__
from navviz.commands import (
    costmap_cmds,
    drive_cmds,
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
                   evaluate_cmds, drive_cmds)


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


def _stdout_closed() -> int:
    """The reader of our stdout went away (``navviz info | head -2``): stop quietly, like cat."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())  # so the interpreter's final flush does not fail again
    return 141  # 128 + SIGPIPE, what a shell reports for a command killed by a closed pipe


def main(argv: list[str] | None = None) -> int:
    """Run one subcommand; returns the process exit code.

    User errors (NavvizError) and failures of the machine (OSError: a read-only or full
    output folder; MemoryError) are one line on stderr and exit 1.
    """
    args = build_parser().parse_args(argv)
    try:
        rc = int(args.func(args) or 0)
        sys.stdout.flush()  # a closed pipe shows here, inside the handlers below, not at exit
        return rc
    except NavvizError as exc:
        print(f"navviz {args.command}: error: {exc}", file=sys.stderr)
        return 1
    except BrokenPipeError:
        return _stdout_closed()
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"navviz {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 1
    except MemoryError:
        print(f"navviz {args.command}: error: out of memory (is an input far larger than it should be?)",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"navviz {args.command}: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
