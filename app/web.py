"""The web page at `/`: runs with live progress and, per run, an interactive Pareto front.

The page is `app/static/index.html`: self-contained (inline CSS and JavaScript, the front
drawn as SVG), so nothing is fetched from outside the server.  Hovering a point shows its
design; clicking downloads it as JSON.
"""

from functools import cache
from importlib import resources


@cache
def index_html() -> str:
    return resources.files("app").joinpath("static", "index.html").read_text(encoding="utf-8")
