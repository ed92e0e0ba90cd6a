"""The page's web app: its three assets and one websocket, all under /<token>/.

Anything without the token in its path, or sent from another Origin, is refused with 403
before it reaches a route (a websocket is closed before it is accepted, which the server
answers with 403). The websocket pushes the run, its events and its latest frame at a fixed
rate, and takes the page's stop and resume requests.
"""
from __future__ import annotations

import asyncio
import json
import math
import secrets
from importlib import resources
from typing import Any

from starlette.applications import Starlette
from starlette.responses import PlainTextResponse, Response
from starlette.routing import Route, WebSocketRoute
from starlette.websockets import WebSocket, WebSocketDisconnect

from mitotiani.live.hold import OperatorHold
from mitotiani.live.state import LiveState

PUSH_HZ = 20.0
_ASSETS = {"": ("index.html", "text/html; charset=utf-8"),
           "live.js": ("live.js", "text/javascript; charset=utf-8"),
           "live.css": ("live.css", "text/css; charset=utf-8")}
# The page loads only its own files, and no other site may frame its buttons.
_HEADERS = {"Cache-Control": "no-store", "X-Frame-Options": "DENY",
            "Content-Security-Policy": "default-src 'self'; frame-ancestors 'none'"}


def _clean(value: Any) -> Any:
    """JSON has no NaN: an event's non-finite number becomes null."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _clean(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_clean(v) for v in value]
    return value


class _Guard:
    """ASGI middleware: the token as the first path segment, and our own Origin."""

    def __init__(self, app, token: str, origins: frozenset[str] | None):
        self.app, self.token, self.origins = app, token.encode(), origins

    def _allowed(self, scope) -> bool:
        segment = scope["path"].split("/")[1] if scope["path"].startswith("/") else ""
        if not secrets.compare_digest(segment.encode(), self.token):
            return False
        headers = dict(scope.get("headers") or [])
        origin = headers.get(b"origin")
        if origin is None:             # not a browser, or a plain same-origin GET
            return True
        if self.origins is None:       # bound to every address: same origin as the Host
            return origin.decode("latin-1") == "http://" + headers.get(b"host", b"").decode("latin-1")
        return origin.decode("latin-1") in self.origins

    async def __call__(self, scope, receive, send):
        if scope["type"] not in ("http", "websocket") or self._allowed(scope):
            await self.app(scope, receive, send)
        elif scope["type"] == "http":
            await PlainTextResponse("forbidden", status_code=403)(scope, receive, send)
        else:
            await receive()                          # websocket.connect
            await send({"type": "websocket.close", "code": 1008})


def live_app(state: LiveState, hold: OperatorHold, token: str, *,
             origins: frozenset[str] | None, push_hz: float = PUSH_HZ) -> _Guard:
    files = resources.files("mitotiani.live") / "static"
    assets = {name: ((files / filename).read_bytes(), media) for name, (filename, media)
              in _ASSETS.items()}

    async def asset(request):
        found = assets.get(request.path_params.get("name", ""))
        if found is None:
            return PlainTextResponse("not found", status_code=404)
        body, media = found
        return Response(body, media_type=media, headers=_HEADERS)

    def control(text: str) -> None:
        try:
            msg = json.loads(text)
        except ValueError:
            return
        if not isinstance(msg, dict) or msg.get("type") not in ("stop", "resume"):
            return
        robot = msg.get("robot")
        if robot is None or isinstance(robot, str):
            hold.request(msg["type"] == "stop", robot, state.latest_t, reason="operator page")

    async def push(ws: WebSocket) -> None:
        try:
            await push_forever(ws)
        except (WebSocketDisconnect, RuntimeError, OSError):
            pass                       # the page went away: the receiving side ends too

    async def push_forever(ws: WebSocket) -> None:
        run_header, frame_id, event_id = None, -1, 0
        clock = asyncio.get_running_loop().time
        period, due = 1.0 / push_hz, clock()
        while True:
            header, event_id, events = state.updates(event_id)
            if header is not None and header is not run_header:
                message = header
                if run_header is None or header["id"] != run_header["id"]:
                    message = {**header, "errors": state.history()}   # the chart so far
                await ws.send_text(json.dumps(_clean(message)))
                run_header = header
            if events:
                await ws.send_text(json.dumps({"type": "events", "events": _clean(events)},
                                              default=str))
            new_id, text = state.frame_json()
            if text is not None and new_id != frame_id:
                await ws.send_text(text)
            frame_id = new_id
            # A fixed rate: the time spent sending is not added to the period; a page
            # that fell behind gets the latest frame next, not a burst of the missed ones.
            due = max(due + period, clock())
            await asyncio.sleep(due - clock())

    async def socket(ws: WebSocket) -> None:
        await ws.accept()
        pusher = asyncio.create_task(push(ws))
        try:
            while True:
                message = await ws.receive()
                if message["type"] == "websocket.disconnect":
                    break
                control(message.get("text") or "")     # a binary frame is no request
        finally:
            pusher.cancel()

    prefix = f"/{token}/"
    app = Starlette(routes=[Route(prefix, asset), Route(prefix + "{name:str}", asset),
                            WebSocketRoute(prefix + "ws", socket)])
    return _Guard(app, token, origins)
