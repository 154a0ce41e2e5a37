"""The web page at `/`: runs with live progress and, per run, an interactive Pareto front.

`router` serves four fixed files of the `app` package and nothing else (no path
parameter: nothing a client sends becomes a path):

* ``/``               app/static/index.html  markup only,
* ``/static/app.js``  app/static/app.js      all the script,
* ``/static/app.css`` app/static/app.css     all the styles,
* ``/favicon.ico``    app/static/favicon.svg an SVG icon.

Each answer carries a strict Content-Security-Policy (no inline script or style, no other
origin), ``nosniff`` and ``no-referrer``.  The script builds the page from the JSON API
with DOM nodes and ``textContent`` only, so stored run names, errors and front or history
keys and values are shown as text, never interpreted as markup.  Hovering a point of the
front shows its design; clicking downloads it as JSON.  Mutating requests (cancel, delete)
send a JSON body with ``Content-Type: application/json`` and, when set in the page, the API
token as ``Authorization: Bearer``.
"""

from __future__ import annotations

from functools import cache
from importlib import resources

from fastapi import APIRouter
from fastapi.responses import Response

__all__ = ["router", "SECURITY_HEADERS", "CSP"]

CSP = ("default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; connect-src 'self'; "
       "base-uri 'none'; form-action 'self'; frame-ancestors 'none'")
SECURITY_HEADERS = {
    "Content-Security-Policy": CSP,
    "X-Content-Type-Options": "nosniff",
    "Referrer-Policy": "no-referrer",
    "Cache-Control": "no-cache",
}

# URL -> (file in app/static, media type): the only files served
FILES = {
    "/": ("index.html", "text/html; charset=utf-8"),
    "/static/app.js": ("app.js", "text/javascript; charset=utf-8"),
    "/static/app.css": ("app.css", "text/css; charset=utf-8"),
    "/favicon.ico": ("favicon.svg", "image/svg+xml"),
}


@cache
def _read(name: str) -> bytes:
    return resources.files("app").joinpath("static", name).read_bytes()


def _route(name: str, media_type: str):
    def serve() -> Response:
        return Response(_read(name), media_type=media_type, headers=SECURITY_HEADERS)

    serve.__name__ = f"web_{name.replace('.', '_')}"
    return serve


router = APIRouter(tags=["web"])
for _path, (_name, _media_type) in FILES.items():
    router.add_api_route(_path, _route(_name, _media_type), methods=["GET"], include_in_schema=False,
                         response_class=Response)
