"""``report.html``: the run report as one self-contained page, and atomic file writes.

The page is rendered from the text of ``report.md`` (the subset of Markdown the report uses:
headings, pipe tables, bullet lists, paragraphs, rules, images on a line of their own, inline
code and bold), so both always say the same. Every image is embedded as a base64 ``data:image/png`` URI,
the CSS is inline, and there is no script and no external URL: a browser opens the file from
disk without a server. While the run is running the page carries
``<meta http-equiv="refresh" content="N">`` so an open browser tab reloads it; the final page
does not.

Files are written atomically (a temporary file in the same directory, then :func:`os.replace`),
so a browser reloading mid-write never sees half a page.
"""

from __future__ import annotations

import base64
import html
import os
import re
import threading
from pathlib import Path

__all__ = ["REFRESH_S", "markdown_to_html", "write_atomic", "write_html"]

#: Seconds between reloads of the page in a browser while the run is running.
REFRESH_S = 5

_CSS = """
body { font-family: system-ui, -apple-system, "Segoe UI", sans-serif; margin: 1.5em auto;
       max-width: 1150px; padding: 0 1em; color: #1d1d1f; line-height: 1.4; }
h1 { font-size: 1.5em; border-bottom: 2px solid #ccc; padding-bottom: .2em; }
h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: .6em 0; font-size: .9em; }
th, td { border: 1px solid #ccc; padding: .25em .55em; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
tr:nth-child(even) td { background: #fafafa; }
img { max-width: 100%; height: auto; border: 1px solid #eee; }
code { background: #f3f3f3; padding: 0 .2em; border-radius: 3px; }
.state { padding: .5em .8em; border-radius: 4px; margin: .8em 0; }
.running { background: #fff6d6; border: 1px solid #e6c200; }
.stopped { background: #e6f4ea; border: 1px solid #6cbf84; }
"""
_IMAGE = re.compile(r"^!\[([^\]]*)\]\(([^)\s]+)\)$")
_CODE = re.compile(r"`([^`]+)`")
_BOLD = re.compile(r"\*\*([^*]+)\*\*")


def _inline(text: str) -> str:
    """Escape ``text`` and render inline code and bold."""
    out = html.escape(text, quote=False)
    out = _CODE.sub(r"<code>\1</code>", out)
    return _BOLD.sub(r"<strong>\1</strong>", out)


def _cells(line: str) -> list[str]:
    return [c.strip() for c in line.strip().strip("|").split("|")]


def _table(lines: list[str]) -> str:
    head, rule, body = _cells(lines[0]), _cells(lines[1]), [_cells(x) for x in lines[2:]]
    right = [c.endswith(":") for c in rule]
    out = ["<table>", "<tr>" + "".join(f"<th>{_inline(c)}</th>" for c in head) + "</tr>"]
    for row in body:
        tds = [
            f'<td class="num">{_inline(c)}</td>' if j < len(right) and right[j] else
            f"<td>{_inline(c)}</td>"
            for j, c in enumerate(row)
        ]  # fmt: skip
        out.append("<tr>" + "".join(tds) + "</tr>")
    return "\n".join([*out, "</table>"])


def _image(alt: str, src: str, base: Path) -> str:
    """``<img>`` with the PNG ``base / src`` embedded (a note instead when it is missing)."""
    path = base / src
    try:
        data = base64.b64encode(path.read_bytes()).decode("ascii")
    except OSError:
        return f"<p><em>(figure {html.escape(src)} not written yet)</em></p>"
    return (
        f'<figure><img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'
        f"<figcaption>{html.escape(src)}</figcaption></figure>"
    )


def _blocks(markdown: str) -> list[list[str]]:
    """Lines grouped into blocks: blank lines separate; a heading or image is a block alone."""
    blocks: list[list[str]] = []
    current: list[str] = []
    for line in markdown.splitlines():
        if not line.strip():
            if current:
                blocks.append(current)
            current = []
        elif line.startswith("#") or _IMAGE.match(line.strip()):
            if current:
                blocks.append(current)
            blocks.append([line])
            current = []
        else:
            current.append(line)
    if current:
        blocks.append(current)
    return blocks


def markdown_to_html(markdown: str, base: Path) -> str:
    """The body HTML of the report's Markdown; images are read from ``base`` and embedded."""
    parts = []
    for block in _blocks(markdown):
        first = block[0].strip()
        if block == ["---"]:
            parts.append("<hr>")
        elif first.startswith("#"):
            level = min(len(first) - len(first.lstrip("#")), 6)
            parts.append(f"<h{level}>{_inline(first[level:].strip())}</h{level}>")
        elif m := _IMAGE.match(first):
            parts.append(_image(m.group(1), m.group(2), base))
        elif all(x.strip().startswith("|") for x in block) and len(block) >= 2:
            parts.append(_table(block))
        elif all(x.startswith(("- ", "  ")) for x in block):
            items, item = [], ""
            for x in block:
                if x.startswith("- "):
                    if item:
                        items.append(item)
                    item = x[2:]
                else:
                    item += " " + x.strip()
            items.append(item)
            parts.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in items) + "</ul>")
        else:
            parts.append("<p>" + _inline(" ".join(x.strip() for x in block)) + "</p>")
    return "\n".join(parts)


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` through a temporary file in the same directory."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")  # the usual permissions (umask), unlike mkstemp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return path


def write_html(
    markdown: str, out_dir: Path, title: str, running: bool, state: str, refresh_s: int = REFRESH_S
) -> Path:
    """Write ``out_dir/report.html`` from the report's Markdown (atomically).

    Parameters
    ----------
    markdown : str
        The text of ``report.md`` (its images are PNG files in ``out_dir``).
    out_dir : Path
        The run's output directory.
    title : str
        The page title.
    running : bool
        The run is still going: the page reloads itself every ``refresh_s`` s.
    state : str
        One line shown at the top (what the run is doing or why it stopped).
    refresh_s : int
        Reload period while running, s.
    """
    meta = f'<meta http-equiv="refresh" content="{int(refresh_s)}">\n' if running else ""
    css_class = "running" if running else "stopped"
    label = f"Running: this page reloads every {int(refresh_s)} s." if running else "Stopped."
    page = (
        '<!DOCTYPE html>\n<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        f"{meta}<title>{html.escape(title)}</title>\n<style>{_CSS}</style>\n</head>\n<body>\n"
        f'<div class="state {css_class}"><strong>{label}</strong> {_inline(state)}</div>\n'
        f"{markdown_to_html(markdown, out_dir)}\n</body>\n</html>\n"
    )
    return write_atomic(out_dir / "report.html", page)
