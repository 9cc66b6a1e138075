"""Requests the app answers: only those addressed to its own host and port (so that a
page elsewhere cannot reach it through a name that resolves to 127.0.0.1, DNS
rebinding), and changes only from its own pages (a page on another site may send a
form or a fetch to localhost; the browser says where it came from in Origin and
Sec-Fetch-Site, and such a request is refused before it reaches a route).
"""

from __future__ import annotations

import json

MAX_BODY = 256 * 1024          # bytes of a request body: a form is a few hundred
SAFE_METHODS = ("GET", "HEAD")


class SameOrigin:
    """ASGI middleware refusing, with 403 and one JSON message, requests whose Host is
    not one of ``hosts`` ("127.0.0.1:8000", ...) and changes whose Origin is not
    http://one of them; bodies over MAX_BODY get 413."""

    def __init__(self, app, hosts: set[str]):
        self.app, self.hosts = app, {h.lower() for h in hosts}

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = {k.decode("latin-1").lower(): v.decode("latin-1")
                   for k, v in scope.get("headers", [])}
        refusal = self.refusal(scope["method"], headers)
        if refusal is not None:
            return await _answer(send, *refusal)
        return await self.app(scope, receive, send)

    def refusal(self, method: str, headers: dict) -> tuple[int, str] | None:
        host = headers.get("host", "").lower()
        if host not in self.hosts:
            return 403, (f"this server answers requests for {', '.join(sorted(self.hosts))} "
                         f"only, not for '{host[:100]}'")
        if method in SAFE_METHODS:
            return None
        origin = headers.get("origin")
        if origin is not None and origin.lower() not in {f"http://{h}" for h in self.hosts}:
            return 403, f"requests from other sites are refused (origin '{origin[:100]}')"
        if headers.get("sec-fetch-site", "same-origin") not in ("same-origin", "none"):
            return 403, "requests from other sites are refused"
        if not headers.get("content-type", "").startswith("application/json"):
            return 415, "send JSON (Content-Type: application/json)"
        try:
            if int(headers.get("content-length", "0")) > MAX_BODY:
                return 413, f"a request body is at most {MAX_BODY // 1024} KiB"
        except ValueError:
            return 400, "a bad Content-Length"
        return None


async def _answer(send, status: int, message: str) -> None:
    body = json.dumps({"error": {"message": message}}).encode("utf-8")
    await send({"type": "http.response.start", "status": status,
                "headers": [(b"content-type", b"application/json"),
                            (b"content-length", str(len(body)).encode())]})
    await send({"type": "http.response.body", "body": body})
