"""The style editor: a local web page with one slider per style preset and a live side view.

:func:`serve_editor` serves, on 127.0.0.1 only, a page that shows a walk
from the side as a skeleton (in place: the walk frame's travel removed),
one slider per preset in the library, and a button that writes the styled
walk as BVH. Moving a slider asks the server for the walk with those
weights (:meth:`EditorSession.styled`: keyframe presets that fit the
skeleton are embedded first, then proportional presets are blended); the
page redraws it. Every API call needs the session's token (in the page
address the command prints); requests for another host name are refused.

The BVH is written atomically to the path given when the editor started:
an existing file is replaced only with ``force`` or when this session wrote
it; the page reports the write only once the file is in place.
"""

from __future__ import annotations

import hmac
import json
import secrets
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path

import numpy as np

from ...errors import OutputRefused
from ...mocap.body import find_body
from ...mocap.bvh import write_bvh
from ...mocap.motion import Motion, forward_kinematics
from ..preset import list_presets, load_preset
from .apply import EmbedConfig, embed_proportional
from .editor_page import PAGE
from .measure import walk_steps
from .variables import walk_frame

__all__ = ["EditorSession", "side_view", "serve_editor", "EditorServer"]

_MAX_BODY = 64 * 1024


def side_view(motion: Motion, *, body=None) -> dict:
    """A walk seen from its left side, in place, for drawing.

    Returns
    -------
    dict
        ``frames``: (T, J, 2) list of [forward, up] in leg lengths (the
        walk frame's travel removed, floor at 0); ``bones``: [parent, child]
        pairs; ``fps``; ``names``.
    """
    body = body or find_body(motion.skeleton)
    P = forward_kinematics(motion).positions
    steps = walk_steps(motion, body, P)
    step = float(np.median([s.frames for s, _ in steps])) if steps else motion.fps / 2
    frame = walk_frame(P, body, fps=motion.fps, step_frames=step)
    W = frame.to_walk(P)
    ll = float(np.median(np.linalg.norm(P[:, body.left_leg.upper] - P[:, body.left_leg.foot], axis=1))) or 1.0
    hips = set(motion.skeleton.descendants(body.hips))
    bones = [[p, j] for j, p in enumerate(motion.skeleton.parents) if p >= 0 and j in hips and p in hips]
    xy = np.stack([W[..., 2], W[..., 1]], axis=-1) / ll
    return {
        "frames": np.round(xy, 4).tolist(),
        "bones": bones,
        "fps": motion.fps,
        "names": list(motion.skeleton.names),
    }


@dataclass
class EditorSession:
    """What one editor serves: a walk, the library's presets, where the BVH goes.

    Parameters
    ----------
    motion : Motion
    library : path-like or None
    output : Path
    force : bool
        Replace an existing output file.
    """

    motion: Motion
    library: object
    output: Path
    force: bool = False
    token: str = field(default_factory=lambda: secrets.token_urlsafe(18))
    _cache: OrderedDict = field(default_factory=OrderedDict, repr=False)
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _written: bool = False

    def __post_init__(self):
        self.output = Path(self.output)
        self.body = find_body(self.motion.skeleton)
        self.presets = {}
        self.entries = []
        for info in list_presets(self.library):
            entry = {"name": info.name, "method": None, "enabled": False, "reason": info.error}
            if info.error is None:
                p = load_preset(info.path)
                entry["method"] = getattr(p, "method", "keyframe")
                entry["enabled"], entry["reason"] = self._fits(p)
                if entry["method"] == "proportional":
                    entry["pose"] = (p.conceptual.get("styled") or {}).get("pose")
                    entry["timing"] = round(p.timing.ratio, 3)
                if entry["enabled"]:
                    self.presets[info.name] = p
            self.entries.append(entry)

    def _fits(self, preset) -> tuple[bool, str | None]:
        if getattr(preset, "method", "keyframe") == "proportional":
            return True, None
        from ..characteristics import embed

        try:  # a keyframe preset applies where its joints are found
            embed(self.motion, [(preset, 1e-3)], 0, self.motion.n_frames)
        except ValueError as err:
            return False, f"keyframe preset that does not fit this skeleton ({err})"
        return True, None

    def _weights(self, weights) -> tuple:
        if not isinstance(weights, dict):
            raise ValueError("weights must be an object of preset name to number")
        out = []
        for name, w in sorted(weights.items()):
            if name not in self.presets:
                raise ValueError(f"no usable preset named {name!r}")
            if isinstance(w, bool) or not isinstance(w, (int, float)) or not np.isfinite(w) or abs(w) > 3:
                raise ValueError(f"the weight of {name!r} must be a number in -3..3")
            if w != 0:
                out.append((name, round(float(w), 4)))
        return tuple(out)

    def styled(self, weights) -> Motion:
        """The walk with the presets at these weights (``{name: weight}``); cached.

        Raises
        ------
        ValueError
            Unknown preset or bad weight.
        """
        key = self._weights(weights)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
        m = self.motion
        kinds = {n: getattr(self.presets[n], "method", "keyframe") for n, _ in key}
        keyframe = [(self.presets[n], w) for n, w in key if kinds[n] != "proportional"]
        prop = [(self.presets[n], w) for n, w in key if kinds[n] == "proportional"]
        if keyframe:
            from ..characteristics import embed

            m = embed(m, keyframe, 0, m.n_frames)
        if prop:
            m = embed_proportional(m, prop, config=EmbedConfig(), body=self.body)
        with self._lock:
            self._cache[key] = m
            while len(self._cache) > 16:
                self._cache.popitem(last=False)
        return m

    def write(self, weights) -> Path:
        """Write the styled walk to the output BVH (atomically).

        Raises
        ------
        OutputRefused
            The file exists, was not written by this session, and ``force`` is off.
        """
        m = self.styled(weights)
        with self._lock:
            write_bvh(m, self.output, force=self.force or self._written)
            self._written = True
        return self.output


class _Handler(BaseHTTPRequestHandler):
    server: EditorServer

    def log_message(self, format, *args):  # quiet by default
        if self.server.verbose:
            super().log_message(format, *args)

    def _send(self, status, body: bytes, ctype="application/json; charset=utf-8"):
        self.send_response(status)
        self.send_header("Content-Type", ctype)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header(
            "Content-Security-Policy",
            "default-src 'self'; script-src 'unsafe-inline'; style-src 'unsafe-inline'",
        )
        self.end_headers()
        self.wfile.write(body)

    def _json(self, status, obj):
        self._send(status, json.dumps(obj).encode())

    def _host_ok(self) -> bool:
        host = (self.headers.get("Host") or "").rsplit(":", 1)[0].strip("[]")
        return host in ("127.0.0.1", "localhost")

    def _token_ok(self, given: str | None) -> bool:
        return bool(given) and hmac.compare_digest(given, self.server.session.token)

    def do_GET(self):  # noqa: N802 - http.server's name
        from urllib.parse import parse_qs, urlsplit

        if not self._host_ok():
            return self._json(HTTPStatus.FORBIDDEN, {"error": "wrong host"})
        url = urlsplit(self.path)
        token = (parse_qs(url.query).get("token") or [None])[0]
        if url.path == "/":
            if not self._token_ok(token):
                return self._send(
                    HTTPStatus.FORBIDDEN,
                    b"open the address the editor printed (with its token)\n",
                    "text/plain",
                )
            s = self.server.session
            page = PAGE.replace("__TOKEN__", json.dumps(s.token)).replace(
                "__TITLE__", "videoloop style editor"
            )
            return self._send(HTTPStatus.OK, page.encode(), "text/html; charset=utf-8")
        if url.path == "/api/state":
            if not self._token_ok(self.headers.get("X-Videoloop-Token")):
                return self._json(HTTPStatus.FORBIDDEN, {"error": "bad token"})
            s = self.server.session
            return self._json(
                HTTPStatus.OK,
                {
                    "walk": {"name": s.motion.name, "frames": s.motion.n_frames, "fps": s.motion.fps},
                    "presets": s.entries,
                    "output": str(s.output),
                },
            )
        return self._json(HTTPStatus.NOT_FOUND, {"error": "not found"})

    def do_POST(self):  # noqa: N802
        if not self._host_ok():
            return self._json(HTTPStatus.FORBIDDEN, {"error": "wrong host"})
        if not self._token_ok(self.headers.get("X-Videoloop-Token")):
            return self._json(HTTPStatus.FORBIDDEN, {"error": "bad token"})
        try:
            n = int(self.headers.get("Content-Length") or 0)
        except ValueError:
            n = -1
        if not 0 <= n <= _MAX_BODY:
            return self._json(HTTPStatus.REQUEST_ENTITY_TOO_LARGE, {"error": "request too large"})
        try:
            req = json.loads(self.rfile.read(n) or b"{}")
            weights = req.get("weights", {}) if isinstance(req, dict) else None
            s = self.server.session
            if self.path == "/api/preview":
                m = s.styled(weights)
                view = side_view(m, body=s.body)
                return self._json(HTTPStatus.OK, dict(view, n_frames=m.n_frames))
            if self.path == "/api/write":
                path = s.write(weights)
                return self._json(HTTPStatus.OK, {"path": str(path), "frames": s.styled(weights).n_frames})
        except OutputRefused as err:
            return self._json(HTTPStatus.CONFLICT, {"error": str(err)})
        except (ValueError, TypeError, AttributeError, json.JSONDecodeError) as err:
            return self._json(HTTPStatus.BAD_REQUEST, {"error": str(err)})
        return self._json(HTTPStatus.NOT_FOUND, {"error": "not found"})


class EditorServer(ThreadingHTTPServer):
    """The editor's HTTP server (bound to 127.0.0.1)."""

    daemon_threads = True

    def __init__(self, session: EditorSession, *, port: int = 0, verbose: bool = False):
        self.session = session
        self.verbose = verbose
        super().__init__(("127.0.0.1", port), _Handler)

    @property
    def url(self) -> str:
        """The page's address, with the session token."""
        return f"http://127.0.0.1:{self.server_address[1]}/?token={self.session.token}"


def serve_editor(session: EditorSession, *, port: int = 0, verbose: bool = False) -> EditorServer:
    """A started editor server (serving in a background thread); ``.shutdown()`` stops it."""
    server = EditorServer(session, port=port, verbose=verbose)
    threading.Thread(target=server.serve_forever, name="videoloop-style-editor", daemon=True).start()
    return server
