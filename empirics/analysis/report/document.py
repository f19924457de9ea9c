"""What a report section computes, as data, and the one renderer that writes it as markdown.

A section is a :class:`Section`: a sequence of blocks (a heading, a paragraph, a table of
rows) and the numbers behind them (``Section.tables``, what :attr:`Report.tables` holds for
it). Sections build blocks; only :func:`render` writes markdown, every block followed by
one blank line:

>>> render(Section((Heading("Title"), Table(("a", "b"), (("1", "2"),)))))
['## Title', '', '| a | b |', '|---|---|', '| 1 | 2 |', '']
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterable, Mapping, Sequence
from typing import Any


@dataclasses.dataclass(frozen=True)
class Heading:
    """A section title (``level`` 2) or a subsection title (3)."""

    text: str
    level: int = 2


@dataclasses.dataclass(frozen=True)
class Paragraph:
    """One paragraph of prose."""

    text: str


@dataclasses.dataclass(frozen=True)
class Table:
    """A table: column names and rows of already formatted cells, each row as wide as the
    header (a row of another width would render as a shifted markdown row)."""

    header: tuple[str, ...]
    rows: tuple[tuple[Any, ...], ...]

    def __post_init__(self) -> None:
        for row in self.rows:
            if len(row) != len(self.header):
                raise ValueError(
                    f"a table row has {len(row)} cells, its header {len(self.header)}: {row!r:.120}"
                )

    @classmethod
    def of(cls, header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Table:
        """A table from any sequences (lists of cells, say)."""
        return cls(tuple(header), tuple(tuple(r) for r in rows))


@dataclasses.dataclass(frozen=True)
class Markdown:
    """Lines a section provider outside this package has already written, kept as given."""

    lines: tuple[str, ...]


Block = Heading | Paragraph | Table | Markdown


@dataclasses.dataclass(frozen=True)
class Section:
    """A report section: its blocks in order and the numbers behind them."""

    blocks: tuple[Block, ...]
    tables: Mapping[str, Any] = dataclasses.field(default_factory=dict)

    @property
    def title(self) -> str:
        """The text of the section's first heading."""
        first = self.blocks[0] if self.blocks else None
        if not isinstance(first, Heading):
            raise ValueError(f"a report section starts with a heading, not {first!r}")
        return first.text


def markdown_table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> list[str]:
    """A GitHub markdown table, each cell written with ``str``, then a blank line."""
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(str(c) for c in r) + " |" for r in rows]
    return out + [""]


def render_block(block: Block) -> list[str]:
    """One block's markdown lines, the blank line after it included."""
    if isinstance(block, Heading):
        return ["#" * block.level + " " + block.text, ""]
    if isinstance(block, Paragraph):
        return [block.text, ""]
    if isinstance(block, Table):
        return markdown_table(block.header, block.rows)
    if isinstance(block, Markdown):
        return list(block.lines)
    raise TypeError(f"not a report block: {block!r}")


def render(section: Section) -> list[str]:
    """The markdown lines of ``section``."""
    return [line for block in section.blocks for line in render_block(block)]
