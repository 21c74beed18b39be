"""The README stays short and true: its size, its links, and every command it shows."""

from __future__ import annotations

import argparse
import re
from pathlib import Path

from navviz.cli import build_parser
from navviz.ui.app import parse_args as app_parse_args

ROOT = Path(__file__).resolve().parents[2]
README = ROOT / "README.md"
# Pages that other issues write (#16 importers, #17 maps and routes); the README points at them
# already. Until a page exists its link is let through; once it lands, it is checked like any.
PENDING = {"docs/import.md", "docs/maps-routes.md"}


def _readme() -> str:
    return README.read_text()


def test_readme_is_at_most_10_kb() -> None:
    assert README.stat().st_size <= 10 * 1024, f"README.md is {README.stat().st_size} bytes"


# The pages the README's restructure wrote (#19); other pages' links are their owners' to keep.
OWN_DOCS = ("architecture", "session-format", "web-tool", "training", "evaluation", "experiments")


def test_relative_links_resolve() -> None:
    for doc in [README, *(ROOT / "docs" / f"{name}.md" for name in OWN_DOCS), ROOT / "CHANGELOG.md"]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", doc.read_text()):
            if "://" in target:
                continue
            path = (doc.parent / target).resolve()
            rel = path.relative_to(ROOT).as_posix() if path.is_relative_to(ROOT) else target
            if rel in PENDING and not path.exists():
                continue
            assert path.exists(), f"{doc.name} links to {target}, which does not exist"


def test_readme_documents_the_docs_pages() -> None:
    text = _readme()
    for page in ("architecture", "session-format", "training", "evaluation", "experiments"):
        assert f"docs/{page}.md" in text
        assert (ROOT / "docs" / f"{page}.md").is_file()


def _subparsers(parser: argparse.ArgumentParser) -> dict[str, argparse.ArgumentParser]:
    action = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(action.choices)


def _has_subparsers(parser: argparse.ArgumentParser) -> bool:
    return any(isinstance(a, argparse._SubParsersAction) for a in parser._actions)


def _shown_commands(text: str) -> list[str]:
    """Every inline-code span of the README that starts with ``navviz `` or ``python app.py``."""
    spans = re.findall(r"`([^`\n]+)`", re.sub(r"```.*?```", "", text, flags=re.S))
    return [s for s in spans if s.startswith(("navviz ", "python app.py"))]


def test_every_subcommand_is_in_the_cli_table() -> None:
    text = _readme()
    table = text[text.index("## Command line"):]
    table = table[: table.index("\n## ", 1)]
    for name in _subparsers(build_parser()):
        assert f"`navviz {name}" in table, f"navviz {name} is missing from the README's CLI table"


def test_every_command_shown_exists_with_its_options() -> None:
    subs = _subparsers(build_parser())
    shown = _shown_commands(_readme())
    assert len(shown) >= len(subs)
    for span in shown:
        words = span.split()
        flags = [w.strip("[],") for w in words if w.lstrip("[").startswith("--")]
        if words[0] == "python":
            for flag in flags:  # app.py's options all take one value; an unknown one exits
                app_parse_args([flag, "x"])
            continue
        if words[1].startswith("-") or words[1].isupper():  # `navviz --help`, `navviz COMMAND --help`
            assert set(flags) <= set(build_parser()._option_string_actions) | {"--help"}
            continue
        assert words[1] in subs, f"README shows `{span}`: no subcommand {words[1]!r}"
        parsers = [subs[words[1]]]
        nested = _subparsers(parsers[0]) if _has_subparsers(parsers[0]) else {}
        if nested:  # `navviz import rosbag ...`, or `navviz import {rosbag,kitti} ...`: each named one
            names = words[2].strip("{}").split(",")
            assert all(n in nested for n in names), f"README shows `{span}`: no {words[1]} {words[2]}"
            parsers = [nested[n] for n in names]
        for parser in parsers:
            for flag in flags:
                assert flag in parser._option_string_actions, f"README shows `{span}`: no option {flag}"
