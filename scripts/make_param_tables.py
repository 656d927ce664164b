#!/usr/bin/env python3
"""Fill the parameter tables of docs/*.md from the nodes' parameter descriptions.

    .venv/bin/python scripts/make_param_tables.py            # rewrite the tables in docs/
    .venv/bin/python scripts/make_param_tables.py --check    # exit 1 if a table is out of date

Each table sits between ``<!-- BEGIN generated: <node> parameters -->`` and
``<!-- END generated: <node> parameters -->`` (``<node>`` the ROS node name) and lists every
parameter the node declares: key | default | unit | rule | description, made from
``thrust_estimator.config.parameters.node_parameters`` (``describe()`` of the node's config
classes, the same source as the descriptors ``ros2 param describe`` shows and the comments
of config/*.yaml); the defaults are those of the shipped files.
"""

from __future__ import annotations

import argparse
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from thrust_estimator.config import yaml_float
from thrust_estimator.config.parameters import NODES, NodeParameter, node_parameters

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = {
    "plant_simulator": "plant.md",
    "thrust_estimator": "estimator.md",
    "shaft_speed_controller": "controller.md",
}
"""Node name -> the docs page that holds its parameter table."""

_BLOCK = re.compile(
    r"(?P<begin><!-- BEGIN generated: (?P<node>[\w/]+) parameters -->\n)(?P<body>.*?)"
    r"(?P<end><!-- END generated: (?P=node) parameters -->)",
    re.DOTALL,
)


def begin_marker(node: str) -> str:
    """The line that opens the table of ``node``."""
    return f"<!-- BEGIN generated: {node} parameters -->"


def end_marker(node: str) -> str:
    """The line that closes the table of ``node``."""
    return f"<!-- END generated: {node} parameters -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _default(value: Any) -> str:
    if isinstance(value, bool):
        return f"`{str(value).lower()}`"
    if isinstance(value, str):
        return f"`{value}`"
    if isinstance(value, float):
        return yaml_float(value, digits=6)
    if isinstance(value, (list, tuple)):
        if len(value) > 4:
            return f"{len(value)} values"
        return "[" + ", ".join(_default(v) for v in value) + "]"
    return str(value)


def parameter_table(parameters: Sequence[NodeParameter]) -> str:
    """The markdown table of ``parameters``: key | default | unit | rule | description."""
    rows = ["| key | default | unit | rule | description |", "| --- | --- | --- | --- | --- |"]
    for p in parameters:
        spec = p.spec
        unit, rule, doc = (spec.unit, spec.rule, spec.doc) if spec is not None else ("", "", p.description)
        if p.read_only:
            rule = f"{rule}; read-only" if rule else "read-only"
        cells = (f"`{p.name}`", _default(p.default), unit, rule, doc)
        rows.append("| " + " | ".join(_cell(c) for c in cells) + " |")
    return "\n".join(rows) + "\n"


def blocks(markdown: str) -> dict[str, str]:
    """``{node: table text}`` of every generated block of ``markdown``."""
    return {m["node"]: m["body"] for m in _BLOCK.finditer(markdown)}


def fill(markdown: str, node: str, table: str) -> str:
    """``markdown`` with the block of ``node`` replaced by ``table``; ValueError if it has none."""
    found = False

    def repl(m: re.Match[str]) -> str:
        nonlocal found
        if m["node"] != node:
            return m[0]
        found = True
        return m["begin"] + table + m["end"]

    out = _BLOCK.sub(repl, markdown)
    if not found:
        raise ValueError(f"no block {begin_marker(node)} ... {end_marker(node)}")
    return out


def render_page(markdown: str) -> str:
    """``markdown`` with every generated parameter block filled (a block of an unknown node is an error)."""
    for node in blocks(markdown):
        if node not in NODES:
            raise ValueError(f"{begin_marker(node)}: {node!r} is not a node ({', '.join(NODES)})")
        markdown = fill(markdown, node, parameter_table(node_parameters(node)))
    return markdown


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    ap.add_argument("--docs", type=Path, default=DOCS, help="folder of the markdown pages (default docs/)")
    ap.add_argument("--check", action="store_true", help="exit 1 if a table is out of date; write nothing")
    args = ap.parse_args(argv)
    stale = []
    for page in sorted(args.docs.glob("*.md")):
        text = page.read_text(encoding="utf-8")
        new = render_page(text)
        if new == text:
            continue
        stale.append(page)
        if not args.check:
            page.write_text(new, encoding="utf-8")
    for page in stale:
        print(f"{page}: {'out of date' if args.check else 'tables updated'}", file=sys.stderr)
    return 1 if args.check and stale else 0


if __name__ == "__main__":
    sys.exit(main())
