"""The console's page as one document: index.html with its style and script put inline (the
map's drawing is the report's, MAP_SCRIPT), so it loads with nothing from anywhere else. With
`embedded` data it is the read-only page over a finished run (replay.py): no server behind it."""

from __future__ import annotations

import json
from importlib import resources
from typing import Any

from ..report.html import MAP_SCRIPT

__all__ = ["page_html"]


def page_html(embedded: dict[str, Any] | None = None) -> str:
    files = resources.files(__package__).joinpath("static")
    html = files.joinpath("index.html").read_text(encoding="utf-8")
    css = files.joinpath("console.css").read_text(encoding="utf-8")
    js = files.joinpath("console.js").read_text(encoding="utf-8")
    data = ""
    if embedded is not None:
        text = json.dumps(embedded, separators=(",", ":")).replace("</", "<\\/")
        data = f'<script id="console-data" type="application/json">{text}</script>'
    return html.replace("/*STYLE*/", css).replace("<script>/*SCRIPT*/</script>",
                                                  f"{data}<script>{MAP_SCRIPT}{js}</script>")
