"""The generator of the checked-in index modules, shared by the two layout modules.

A layout module (:mod:`dil_app.vehicle.layout`, :mod:`dil_app.ecu.kernel_layout`) declares
its :class:`~dil_app.vehicle.layout.Layout` objects and one :class:`IndexGenerator`, which
writes the index module (one commented ``PREFIX_NAME = i`` line per slot or block) and the
layout module's own generated import block (between its ``BEGIN/END generated imports``
markers, so code keeps reading ``L.P_DT``), checks both against the layouts, and runs the
``python -m <layout module> [--write | --check]`` command::

    GENERATOR = IndexGenerator(command="dil_app.vehicle.layout", source=Path(__file__).resolve(),
                               indices=..., indices_module="dil_app.vehicle.indices", header=...,
                               layouts=LAYOUTS, exported=EXPORTED, alias="L")
    if __name__ == "__main__":
        raise SystemExit(GENERATOR.main())
    else:
        GENERATOR.check_current()      # a stale index module is an ImportError, never wrong slots
"""

from __future__ import annotations

import dataclasses
import sys
import textwrap
from pathlib import Path
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from dil_app.vehicle.layout import Layout

WIDTH = 110  # [characters] the generated lines' width (the project's line length)


def _comment(layout: Layout, name: str) -> str:
    text = f"[{layout.units[name]}] {layout.meanings[name]}"
    if name in layout.blocks:
        start, n = layout.blocks[name]
        parts = layout.parts.get(name)
        text += f" ({start}..{start + n - 1}: {' '.join(parts) if parts else f'{n} slots'})"
    return text


def _line(lhs: str, width: int, comment: str) -> str:
    """``lhs  # comment``, the comment wrapped onto ``#`` lines under it past WIDTH columns."""
    indent = " " * width + "  # "
    span = comment.rfind(" (")  # keep a block's "(start..end: ...)" on one line
    if comment.endswith(")") and ".." in comment[span:]:
        comment = comment[:span] + comment[span:].replace(" ", "\0")
    parts = textwrap.wrap(comment, WIDTH - len(indent) - 2, break_on_hyphens=False)
    return (f"{lhs:<{width}}  # " + ("\n" + indent + "  ").join(parts) + "\n").replace("\0", " ")


def render_indices(header: str, layouts) -> str:
    """The text of a generated index module.

    Args:
        header: The module's opening text (docstring, ``# fmt: off``).
        layouts: The layouts written, in order.

    Returns:
        ``header``, then one commented line per slot or block of each layout and its
        ``PREFIX_SIZE``.

    Raises:
        ValueError: Two layouts define the same constant.
    """
    names = [k for layout in layouts for k in layout.constants()]
    if len(set(names)) != len(names):
        raise ValueError(f"two layouts define {sorted({k for k in names if names.count(k) > 1})}")
    lines = [header]
    for layout in layouts:
        lines.append(f"\n# {'-' * 6} {layout.prefix}_: {layout.title}\n")
        width = max(len(f"{layout.prefix}_{n} = {i}") for n, i in layout.index.items())
        for name, i in layout.index.items():
            lines.append(_line(f"{layout.prefix}_{name} = {i}", width, _comment(layout, name)))
        lines.append(f"{layout.prefix}_SIZE = {layout.size}\n")
    return "".join(lines)


def import_block(module: str, alias: str, layouts) -> str:
    """The ``from <module> import (...)`` block re-exporting every constant of ``layouts``."""
    names = sorted(k for layout in layouts for k in layout.constants())
    rows, row = [], "   "
    for name in names:
        if len(row) + len(name) + 2 > WIDTH:
            rows.append(row.rstrip())
            row = "   "
        row += f" {name},"
    rows.append(row.rstrip())
    first = f"from {module} import (  # noqa: F401  (re-exported: code reads them as {alias}.<NAME>)"
    return first + "\n" + "\n".join(rows) + "\n)\n"


@dataclasses.dataclass
class IndexGenerator:
    """Writes and checks one layout module's index module and import block.

    Mutable on purpose: a test points ``indices`` at a stale copy to see ``--check`` fail.

    Attributes:
        command: The layout module's dotted name (``python -m <command> --write``).
        source: The layout module's file (its import block is rewritten in place).
        indices: The generated index module's file.
        indices_module: The index module's dotted name (the import block imports from it).
        header: The index module's opening text.
        layouts: The layouts written into the index module.
        exported: The layouts whose constants the layout module re-exports.
        alias: How code names the layout module (``L``, ``K``), for the import block's comment.
    """

    command: str
    source: Path
    indices: Path
    indices_module: str
    header: str
    layouts: tuple
    exported: tuple
    alias: str

    def _markers(self) -> tuple[str, str]:
        return (f"# isort: off\n# BEGIN generated imports (python -m {self.command} --write)\n",
                "# END generated imports\n# isort: on\n")

    def render(self) -> str:
        """The text of the index module for the layouts as they are."""
        return render_indices(self.header, self.layouts)

    def import_block(self) -> str:
        """The layout module's ``from <index module> import (...)`` block."""
        return import_block(self.indices_module, self.alias, self.exported)

    def with_import_block(self, source: str) -> str:
        """``source`` with the text between its generated-imports markers replaced by the block."""
        begin, end = self._markers()
        head, rest = source.split(begin, 1)
        _old, tail = rest.split(end, 1)
        return head + begin + self.import_block() + end + tail

    def stale(self) -> list[str]:
        """The generated files that differ from what the layouts give (empty: all current)."""
        out = []
        if not self.indices.exists() or self.indices.read_text() != self.render():
            out.append(str(self.indices))
        text = self.source.read_text()
        if text != self.with_import_block(text):
            out.append(str(self.source))
        return out

    def check_current(self) -> None:
        """Every constant the layout module re-exports equals its layout's index.

        Raises:
            ImportError: The index module is stale (every quantity would sit in the wrong
                slot without an error).
        """
        me = sys.modules[self.command]
        for layout in self.exported:
            for name, i in layout.constants().items():
                if getattr(me, name, None) != i:
                    raise ImportError(f"{self.indices} is stale ({name} is {getattr(me, name, None)},"
                                      f" the layout says {i}): run python -m {self.command} --write")

    def main(self, argv: list[str] | None = None) -> int:
        """Run ``python -m <command> [--write | --check]``: print, write or check the generated files.

        Args:
            argv: The arguments (None: the process's).

        Returns:
            The process exit code: 1 from ``--check`` when a generated file is stale, else 0.
        """
        import argparse

        ap = argparse.ArgumentParser(prog=f"python -m {self.command}",
                                     description=f"Write {self.indices.name} from the layouts.")
        g = ap.add_mutually_exclusive_group()
        g.add_argument("--write", action="store_true",
                       help=f"write {self.indices.name} and this module's import block")
        g.add_argument("--check", action="store_true", help="exit 1 if either is not what the layouts give")
        args = ap.parse_args(argv)
        if args.check:
            bad = self.stale()
            for path in bad:
                print(f"stale: {path} (python -m {self.command} --write)", file=sys.stderr)
            return 1 if bad else 0
        if args.write:
            self.indices.write_text(self.render())
            self.source.write_text(self.with_import_block(self.source.read_text()))
            print(f"wrote {self.indices} and the import block of {self.source}")
            return 0
        sys.stdout.write(self.render())
        return 0
