"""The one table writer of the reports: aligned plain text or Markdown."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

__all__ = ["format_table"]


def format_table(headers: Sequence, rows: Iterable[Sequence], *, markdown: bool) -> list[str]:
    """Lines of a table: Markdown (``| a | b |``) or plain text indented by two spaces.

    Plain text left-aligns the first column and right-aligns the others, each as wide
    as its widest cell. Cells are formatted with ``str``.

    Examples
    --------
    >>> print("\\n".join(format_table(["mode", "f (Hz)"], [["bounce", "1.11"]], markdown=False)))
      mode    f (Hz)
      bounce    1.11
    >>> format_table(["a", "b"], [[1, 2]], markdown=True)
    ['| a | b |', '|---|---|', '| 1 | 2 |']
    """
    cells = [[str(h) for h in headers]] + [[str(c) for c in row] for row in rows]
    if markdown:
        out = ["| " + " | ".join(cells[0]) + " |", "|" + "|".join("---" for _ in headers) + "|"]
        out += ["| " + " | ".join(row) + " |" for row in cells[1:]]
        return out
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    fmt = "  ".join(f"{{:>{w}}}" if i else f"{{:<{w}}}" for i, w in enumerate(widths))
    return ["  " + fmt.format(*row) for row in cells]
