"""The style editor: a local web page with one slider per style preset and a live side view.

:func:`serve_editor` serves, on 127.0.0.1 only, a page that shows a walk
from the side as a skeleton (in place: the walk frame's travel removed),
one slider per preset in the library, and a button that writes the styled
walk as BVH. Moving a slider asks the server for the walk with those
weights (:meth:`EditorSession.styled`: keyframe presets that fit the
skeleton are embedded first, then proportional presets are blended); the
page redraws it. Every API call needs the session's token (in the page
address the command prints); requests for another host name are refused.

The page also has the procedural modifications of Lehtonen & Takala
(:mod:`videoloop.style.modify`): a motion-path gain, a timing change, one
scale per posture preset and a recipe chooser that sets them
(:class:`Procedural`). They are combined with the presets in the paper's
order: paths (feet repaired), timing, then the presets, then the posture
last. The paths and timing come from the paper's run-time scheme: the short
(gain 0.5) and long (1.5) versions and their timing variants are made once
(:func:`~videoloop.style.modify.precompute_variants`) and interpolated as a
slider moves (:func:`~videoloop.style.modify.blend_variants`); a gain below
0.5 or a timing amount above 1 is outside them and computed exactly
(:func:`~videoloop.style.modify.modify`). At the precomputed points (every
recipe) both give the same walk.

The BVH is written atomically to the path given when the editor started:
an existing file is replaced only with ``force`` or when this session wrote
it; the page reports the write only once the file is in place.
"""

from __future__ import annotations

import dataclasses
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
from ..characteristics import embed
from ..modify import (
    POSTURE_PRESETS,
    RECIPES,
    TIMING_MODES,
    ModifyConfig,
    PathConfig,
    TimingConfig,
    blend_variants,
    mean_key_pose,
    modify,
    posture_last,
    precompute_variants,
)
from ..preset import list_presets, load_preset
from .apply import EmbedConfig, embed_proportional
from .editor_page import PAGE
from .measure import walk_steps
from .variables import walk_frame

__all__ = ["EditorSession", "Procedural", "procedural_choices", "side_view", "serve_editor", "EditorServer"]

_MAX_BODY = 64 * 1024


@dataclass(frozen=True)
class Procedural:
    """The editor's procedural modifications (Lehtonen & Takala), as plain values.

    Parameters
    ----------
    gain : float
        Motion-path band gain (1: paths unchanged), in :attr:`GAIN_RANGE`.
    timing : str
        ``'none'``, ``'constant'`` or ``'accel'``.
    amount : float
        Strength of the timing change, in :attr:`AMOUNT_RANGE`.
    postures : tuple of (str, float)
        Posture presets and their scales (in :attr:`SCALE_RANGE`), non-zero
        only, in the order of :data:`~videoloop.style.modify.POSTURE_PRESETS`
        (the order the recipes apply them in).
    """

    gain: float = 1.0
    timing: str = "none"
    amount: float = 1.0
    postures: tuple = ()

    #: The slider ranges (the page reads them from ``/api/state``).
    GAIN_RANGE = (0.25, 1.5)
    AMOUNT_RANGE = (0.0, 2.0)
    SCALE_RANGE = (-1.0, 2.0)
    #: Band gains of the precomputed short and long versions (interpolated between).
    SHORT_GAIN, LONG_GAIN = 0.5, 1.5

    @classmethod
    def from_request(cls, d) -> Procedural:
        """From the page's ``procedural`` object (``{}`` or None: nothing changed).

        Raises
        ------
        ValueError
            A value of the wrong type or outside its range, an unknown name.
        """
        if d is None:
            return cls()
        if not isinstance(d, dict):
            raise ValueError("procedural must be an object")
        unknown = set(d) - {"paths", "timing", "amount", "postures"}
        if unknown:
            raise ValueError(f"unknown procedural settings: {', '.join(sorted(map(str, unknown)))}")

        def number(v, lo, hi, what):
            if (
                isinstance(v, bool)
                or not isinstance(v, (int, float))
                or not np.isfinite(v)
                or not lo <= v <= hi
            ):
                raise ValueError(f"{what} must be a number in {lo:g}..{hi:g}")
            return round(float(v), 4)

        gain = number(d.get("paths", 1.0), *cls.GAIN_RANGE, "paths")
        timing = d.get("timing", "none")
        if timing not in TIMING_MODES:
            raise ValueError(f"timing must be one of {', '.join(TIMING_MODES)}")
        amount = number(d.get("amount", 1.0), *cls.AMOUNT_RANGE, "the timing amount")
        postures = d.get("postures", {})
        if not isinstance(postures, dict):
            raise ValueError("postures must be an object of posture preset name to scale")
        for name in postures:
            if name not in POSTURE_PRESETS:
                raise ValueError(f"no posture preset named {name!r}")
        scales = {n: number(v, *cls.SCALE_RANGE, f"the scale of {n!r}") for n, v in postures.items()}
        ordered = tuple((n, scales[n]) for n in POSTURE_PRESETS if scales.get(n, 0.0) != 0.0)
        if timing == "none" or amount == 0.0:
            timing, amount = "none", 1.0
        return cls(gain, timing, amount, ordered)

    def config(self) -> ModifyConfig:
        """The same settings as :func:`~videoloop.style.modify.modify`'s configuration."""
        return ModifyConfig(
            paths=PathConfig(gain=self.gain),
            timing=TimingConfig(mode=self.timing, amount=self.amount),
            postures=self.postures,
        )

    def blendable(self) -> bool:
        """Whether the paths and timing lie within the precomputed versions."""
        return self.SHORT_GAIN <= self.gain <= self.LONG_GAIN and (
            self.timing == "none" or self.amount <= 1.0
        )


def procedural_choices() -> dict:
    """What the page offers: ranges, posture presets, and the recipes as slider settings."""
    recipes = []
    for name, r in RECIPES.items():
        t = r.timing
        recipes.append(
            {
                "name": name,
                "letters": r.letters,
                "describe": r.describe(),
                "paths": r.paths_gain,
                "timing": t.mode,
                "amount": t.amount,
                "postures": dict(r.postures),
            }
        )
    return {
        "paths": list(Procedural.GAIN_RANGE),
        "precomputed": [Procedural.SHORT_GAIN, 1.0, Procedural.LONG_GAIN],
        "amount": list(Procedural.AMOUNT_RANGE),
        "scale": list(Procedural.SCALE_RANGE),
        "timing": list(TIMING_MODES),
        "postures": [{"name": n, "what": w} for n, w in POSTURE_PRESETS.items()],
        "recipes": recipes,
    }


def side_view(motion: Motion, *, body=None) -> dict:
    """A walk seen from its left side, in place, for drawing.

    Returns
    -------
    dict
        ``frames``: (T, J, 2) list of [forward, up] in leg lengths (the
        walk frame's travel removed, floor at 0); ``frames3d``: (T, J, 3)
        list of [left, up, forward], the same in 3D; ``bones``: [parent, child]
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
        "frames3d": np.round(W / ll, 4).tolist(),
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
    _variants: object = field(default=None, repr=False)
    _neutral: object = field(default=None, repr=False)
    _variants_lock: threading.Lock = field(default_factory=threading.Lock, repr=False)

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

    def variants(self):
        """The walk's short- and long-path versions and their timings, made once (thread-safe)."""
        with self._variants_lock:
            if self._variants is None:
                self._variants = precompute_variants(
                    self.motion,
                    short_gain=Procedural.SHORT_GAIN,
                    long_gain=Procedural.LONG_GAIN,
                    body=self.body,
                )
            return self._variants

    def _paths_and_timing(self, proc: Procedural) -> Motion:
        """The walk with ``proc``'s paths (feet repaired) and timing: interpolated, or exact outside."""
        if proc.gain == 1.0 and proc.timing == "none":
            return self.motion
        if proc.blendable():
            g = proc.gain
            paths = (g - 1.0) / (1.0 - Procedural.SHORT_GAIN if g < 1.0 else Procedural.LONG_GAIN - 1.0)
            timing = {"none": 0.0, "constant": -proc.amount, "accel": proc.amount}[proc.timing]
            return blend_variants(self.variants(), paths=paths, timing=timing, body=self.body)
        cfg = dataclasses.replace(proc.config(), postures=())
        return modify(self.motion, config=cfg, body=self.body)

    def styled(self, weights, procedural=None) -> Motion:
        """The walk with the presets at these weights (``{name: weight}``) and the procedural changes; cached.

        Order: paths (feet repaired) and timing, then keyframe presets, then
        proportional presets, then the posture presets last.

        Parameters
        ----------
        weights : dict of str to float
        procedural : Procedural or dict or None
            As :meth:`Procedural.from_request` reads it.

        Raises
        ------
        ValueError
            Unknown preset or bad weight or procedural setting.
        """
        proc = procedural if isinstance(procedural, Procedural) else Procedural.from_request(procedural)
        key = (self._weights(weights), proc)
        with self._lock:
            if key in self._cache:
                self._cache.move_to_end(key)
                return self._cache[key]
        m = self._paths_and_timing(proc)
        kinds = {n: getattr(self.presets[n], "method", "keyframe") for n, _ in key[0]}
        keyframe = [(self.presets[n], w) for n, w in key[0] if kinds[n] != "proportional"]
        prop = [(self.presets[n], w) for n, w in key[0] if kinds[n] == "proportional"]
        if keyframe:
            m = embed(m, keyframe, 0, m.n_frames)
        if prop:
            m = embed_proportional(m, prop, config=EmbedConfig(), body=self.body)
        if proc.postures:
            with self._variants_lock:
                if self._neutral is None:
                    self._neutral = mean_key_pose(self.motion, body=self.body)
            m = posture_last(m, proc.postures, original=self.motion, neutral=self._neutral, body=self.body)
            m = m.replace(name=self.motion.name)
        with self._lock:
            self._cache[key] = m
            while len(self._cache) > 16:
                self._cache.popitem(last=False)
        return m

    def write(self, weights, procedural=None) -> Path:
        """Write the styled walk to the output BVH (atomically).

        Raises
        ------
        OutputRefused
            The file exists, was not written by this session, and ``force`` is off.
        """
        m = self.styled(weights, procedural)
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
                    "procedural": procedural_choices(),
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
            proc = req.get("procedural") if isinstance(req, dict) else None
            s = self.server.session
            if self.path == "/api/preview":
                m = s.styled(weights, proc)
                view = side_view(m, body=s.body)
                return self._json(HTTPStatus.OK, dict(view, n_frames=m.n_frames))
            if self.path == "/api/write":
                path = s.write(weights, proc)
                return self._json(
                    HTTPStatus.OK, {"path": str(path), "frames": s.styled(weights, proc).n_frames}
                )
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
    # the path and timing versions are made while the page loads (a request waits for them if early)
    threading.Thread(target=session.variants, name="videoloop-style-variants", daemon=True).start()
    return server
