"""The one error shape of the API, as an exception the routes raise and as the model the
OpenAPI schema declares for every error status.

Every error, of every route, is ``{"error": {"message": ..., "field": ...}}``: `ApiError`
carries the status, the one-line message and the field it concerns (a dotted path, or
None); the handlers in `app.api` turn it, and every other failure, into that body.
"""

from __future__ import annotations

from pydantic import BaseModel, Field
from starlette.exceptions import HTTPException as StarletteHTTPException

__all__ = ["ApiError", "ErrorDetail", "ErrorResponse", "error_responses", "ERROR_DESCRIPTIONS"]


class ApiError(StarletteHTTPException):
    """A client-facing error: status, one-line message, the field it concerns."""

    def __init__(self, status: int, message: str, field: str | None = None, headers: dict | None = None):
        super().__init__(status, message, headers)
        self.message, self.field = message, field


class ErrorDetail(BaseModel):
    """What went wrong, in one line, and where."""

    message: str = Field(description="one line: what is wrong and, where it helps, what to do")
    field: str | None = Field(description="the dotted path of the field or the header concerned, or null")


class ErrorResponse(BaseModel):
    """The body of every error answer (4xx and 5xx), of every route."""

    error: ErrorDetail


#: what each error status means in this API (the OpenAPI descriptions)
ERROR_DESCRIPTIONS = {
    400: "a Host header this server does not answer to (DNS rebinding), or a malformed Content-Length",
    401: "a mutating request without the API token (when SMG_API_TOKEN is set)",
    403: "a cross-origin request (Origin, Referer or Sec-Fetch-Site)",
    404: "no such run (or route)",
    413: "a request body over SMG_MAX_REQUEST_BYTES",
    415: "a POST whose Content-Type is not application/json",
    422: "a bad field, query parameter or body (not JSON, NaN, nested too deeply, a NUL character, too large "
         "a run): `field` is the path",
    429: "a limit of the server: the queue or the store is full, too many event streams (Retry-After)",
    503: "the run store cannot serve now: read-only, full, locked, deleted (Retry-After)",
    500: "a bug: logged on the server, never a traceback",
}


def error_responses(*statuses: int) -> dict[int, dict]:
    """The `responses=` of a route or a router: each status with `ErrorResponse` as its body."""
    return {s: {"model": ErrorResponse, "description": ERROR_DESCRIPTIONS[s]} for s in statuses}
