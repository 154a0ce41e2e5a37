"""The web page at `/`: the design studio (start runs from a form over the presets, watch
and compare them, inspect their designs).

`router` serves four fixed files of the `app` package and nothing else (no path
parameter: nothing a client sends becomes a path):

* ``/``               app/static/index.html  markup only,
* ``/static/app.js``  app/static/app.js      all the script,
* ``/static/app.css`` app/static/app.css     all the styles,
* ``/favicon.ico``    app/static/favicon.svg an SVG icon.

Each answer carries a strict Content-Security-Policy (no inline script or style, no other
origin), ``nosniff`` and ``no-referrer``.  The script builds the page from the JSON API
with DOM nodes and ``textContent`` only, so stored run names, errors, spec fields, design
names and front or history keys and values are shown as text, never interpreted as markup.
The one piece of markup taken from the server, a design's drawing (``POST /draw``), is
parsed with DOMParser as ``image/svg+xml`` (a document that runs nothing, under this CSP),
checked to be an ``<svg>``, stripped of every element but drawing ones and of event-handler,
style and link attributes, and only then imported.  Mutating requests (a new run, cancel,
delete, a drawing, a cycle) send a JSON body with ``Content-Type: application/json`` and,
when set in the page, the API token as ``Authorization: Bearer``; downloads are ``blob:``
links of the page's own making.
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
