"""The HTML page of a run: the summary, the figures (linked by relative name) and the
per-cycle C&C² state table."""

from __future__ import annotations

import html
from collections.abc import Sequence
from pathlib import Path

import pandas as pd

from .atomic import write_text


def write_report(path: Path, title: str, summary: str, images: Sequence[str],
                 cycles: pd.DataFrame) -> Path:
    """A self-contained page next to the figures (linked by relative name)."""
    table = cycles.to_html(index=False, float_format=lambda x: f"{x:.5g}", border=0)
    figs = "\n".join(f'<p><img src="{html.escape(name)}" style="max-width:100%"></p>'
                      for name in images)
    page = (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>{html.escape(title)}"
            f"</title><style>body{{font-family:sans-serif;margin:2em}} td,th{{padding:0 .6em;"
            f"text-align:right}}</style></head><body><h1>{html.escape(title)}</h1>"
            f"<pre>{html.escape(summary)}</pre>{figs}<h2>C&amp;C² states per impact cycle "
            f"[s]</h2>{table}</body></html>\n")
    return write_text(path, page)
