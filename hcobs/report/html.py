"""Self-contained HTML pages from report blocks, figures embedded as base64 PNG.

A report renderer describes its page as a list of blocks: ``("h1", text)``,
``("h2", text)``, ``("p", text)``, ``("table", headers, rows)`` and
``("fig", name, caption)``; :func:`blocks_to_html` turns them into one HTML file
that needs no network and no other file (figures are PNG bytes by name).
"""

from __future__ import annotations

import base64
import html
import io

__all__ = ["CSS", "blocks_to_html", "figure_png"]

CSS = """
body { font-family: system-ui, sans-serif; max-width: 1100px; margin: 2em auto; color: #222;
       line-height: 1.45; padding: 0 1em; }
h1 { font-size: 1.6em; border-bottom: 2px solid #444; }
h2 { font-size: 1.25em; margin-top: 2em; border-bottom: 1px solid #bbb; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.88em; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: right; }
th:first-child, td:first-child { text-align: left; }
th { background: #f0f0f0; }
figure { margin: 1.2em 0; }
figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
"""


def figure_png(fig, *, dpi: int = 90) -> bytes:
    """PNG bytes of a matplotlib Figure (drawn with the Agg canvas, no pyplot state)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig)
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    return buf.getvalue()


def blocks_to_html(title: str, blocks, figures: dict) -> str:
    """One HTML page from blocks; ``fig`` blocks whose name is not in ``figures`` are skipped.

    Examples
    --------
    >>> page = blocks_to_html("t", [("h1", "T"), ("table", ["a"], [[1]])], {})
    >>> "<th>a</th>" in page and "<td>1</td>" in page
    True
    """
    esc = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en">',
        "<head>",
        '<meta charset="utf-8">',
        f"<title>{esc(title)}</title>",
        f"<style>{CSS}</style>",
        "</head>",
        "<body>",
    ]
    for block in blocks:
        kind = block[0]
        if kind in ("h1", "h2"):
            out.append(f"<{kind}>{esc(block[1])}</{kind}>")
        elif kind == "p":
            out.append(f"<p>{esc(block[1])}</p>")
        elif kind == "table":
            out.append("<table>")
            out.append("<tr>" + "".join(f"<th>{esc(str(h))}</th>" for h in block[1]) + "</tr>")
            for row in block[2]:
                out.append("<tr>" + "".join(f"<td>{esc(str(c))}</td>" for c in row) + "</tr>")
            out.append("</table>")
        elif kind == "fig" and block[1] in figures:
            data = base64.b64encode(figures[block[1]]).decode("ascii")
            out.append(
                f'<figure id="fig-{esc(block[1])}"><img alt="{esc(block[2])}" '
                f'src="data:image/png;base64,{data}">'
                f"<figcaption>{esc(block[2])}</figcaption></figure>"
            )
    out += ["</body>", "</html>"]
    return "\n".join(out) + "\n"
