"""The API's routes, one router per resource, and what they share.

* `runs`      ``/runs`` …: queue, list, watch (SSE), cancel, delete; fronts, histories, plots
* `evaluate`  ``POST /evaluate``: one design's stiffness and frequencies
* `presets`   ``GET /presets``
* `health`    ``GET /health``

`deps` holds the route class that parses JSON bodies safely and the dependencies (run
store, settings, same-origin check, API token); `schemas` the request and response
models; `errors` the one error shape.  `app.api.create_app` mounts `ROUTERS` behind its
middleware and error handlers.
"""

from __future__ import annotations

from . import evaluate, health, presets, runs

__all__ = ["ROUTERS"]

#: every router of the API (the web page's is `app.web.router`)
ROUTERS = (runs.router, evaluate.router, presets.router, health.router)
