"""The questionnaire server: an ASGI (Starlette) app, run under uvicorn by ``survey serve``.

Participants: ``GET /`` (consent and instructions) -> ``POST /start`` -> ``GET /p/<token>`` (the next
clip in their own random order, its questions) -> ``POST /p/<token>/answer`` -> ... -> the thank-you
page. The token in the URL lets them stop and come back.

Researcher: ``/admin`` (progress), ``/admin/report`` (the analyses, live), ``/admin/answers.csv``,
with the admin token (``Authorization: Bearer``, or ``/admin?token=`` once, which sets a cookie).

Safety: every form carries an anti-forgery token (an HMAC of a per-browser ``SameSite=Strict``
cookie), and a POST whose ``Origin`` is another site is refused; every value is checked against its
question; media are served only by their clip key from the study's ``media/`` folder; HTML is
escaped (Jinja2 autoescape); pages forbid framing and scripts from elsewhere, and never send their URL
(with its token) to another site as a referrer.
"""

from __future__ import annotations

import dataclasses
import hashlib
import hmac
import re
import secrets
from pathlib import Path

from ..errors import InputUnreadable, OutputRefused
from .analysis import analyse
from .export import answers_csv
from .report import report_html
from .store import open_store
from .study import load_study

__all__ = ["make_app", "SurveyApp", "read_secret", "ServeConfig", "serve_study"]

_TOKEN = re.compile(r"^[A-Za-z0-9_-]{16,64}$")
_MEDIA = re.compile(r"^([0-9a-f]{8,32})\.(mp4|webm)$")
_CSRF_COOKIE = "vl_csrf"
_ADMIN_COOKIE = "vl_admin"
_MEDIA_TYPES = {"mp4": "video/mp4", "webm": "video/webm"}
_CSP = (
    "default-src 'none'; script-src 'self'; style-src 'self'; img-src 'self' data:; media-src 'self'; "
    "form-action 'self'; frame-ancestors 'none'; base-uri 'none'"
)


def read_secret(folder, name: str) -> str:
    """The study's private token ``name`` (``.admin_token`` or ``.secret``)."""
    path = Path(folder) / name
    try:
        value = path.read_text().strip()
    except OSError as err:
        raise InputUnreadable(path, f"cannot read the study's {name} ({err.strerror or err})") from None
    if len(value) < 16:
        raise InputUnreadable(path, f"the study's {name} is damaged (too short)")
    return value


_MAX_FORM_BYTES = 64 * 1024


async def _read_form(request) -> dict | None:
    """A urlencoded form body as ``name -> first value`` (None when malformed or too large)."""
    from urllib.parse import parse_qsl

    if request.headers.get("content-type", "").split(";")[0].strip() != "application/x-www-form-urlencoded":
        return None
    body = b""
    async for chunk in request.stream():
        body += chunk
        if len(body) > _MAX_FORM_BYTES:
            return None
    try:
        pairs = parse_qsl(
            body.decode("utf-8"), keep_blank_values=True, strict_parsing=False, max_num_fields=200
        )
    except (UnicodeDecodeError, ValueError):
        return None
    form: dict = {}
    for key, value in pairs:
        form.setdefault(key, value)
    return form


class SurveyApp:
    """The study's state behind the routes (study, store, secrets, templates)."""

    def __init__(self, folder, *, database=None):
        from jinja2 import Environment, PackageLoader, select_autoescape

        self.folder = Path(folder).resolve()
        self.study = load_study(self.folder)
        self.media_dir = (self.folder / "media").resolve()
        self.admin_token = read_secret(self.folder, ".admin_token")
        self._secret = read_secret(self.folder, ".secret").encode()
        self.store = open_store(database, study=self.study, folder=self.folder)
        self.env = Environment(
            loader=PackageLoader("videoloop.survey", "templates"), autoescape=select_autoescape(["html"])
        )
        self.keys = {c.key: c for c in self.study.clips}

    # ------------------------------------------------------------ helpers

    def csrf_for(self, cookie: str) -> str:
        return hmac.new(self._secret, b"csrf:" + cookie.encode(), hashlib.sha256).hexdigest()

    def is_admin(self, request) -> bool:
        auth = request.headers.get("authorization", "")
        given = (
            auth[7:].strip() if auth.lower().startswith("bearer ") else request.cookies.get(_ADMIN_COOKIE, "")
        )
        return bool(given) and hmac.compare_digest(given.encode(), self.admin_token.encode())

    def render(self, name: str, status: int = 200, *, request=None, cookie=None, **context):
        from starlette.responses import HTMLResponse

        context.setdefault("study", self.study)
        csrf_cookie = cookie
        if request is not None and csrf_cookie is None:
            csrf_cookie = request.cookies.get(_CSRF_COOKIE) or ""
            if not _TOKEN.match(csrf_cookie):
                csrf_cookie = secrets.token_urlsafe(18)
        if csrf_cookie:
            context["csrf"] = self.csrf_for(csrf_cookie)
        html = self.env.get_template(name).render(**context)
        response = HTMLResponse(html, status_code=status)
        if csrf_cookie and request is not None and request.cookies.get(_CSRF_COOKIE) != csrf_cookie:
            response.set_cookie(_CSRF_COOKIE, csrf_cookie, httponly=True, samesite="strict", path="/")
        return response

    def error(self, request, status: int, message: str):
        return self.render("error.html", status, request=request, message=message)

    async def check_form(self, request):
        """The form of a state-changing POST, or None when it may be forged."""
        origin = request.headers.get("origin")
        if origin is not None:
            host = request.headers.get("host", "")
            if origin == "null" or origin.split("://", 1)[-1] != host:
                return None
        if request.headers.get("sec-fetch-site") in ("cross-site", "same-site"):
            return None
        form = await _read_form(request)
        if form is None:
            return None
        cookie = request.cookies.get(_CSRF_COOKIE, "")
        given = str(form.get("csrf", ""))
        if not cookie or not given or not hmac.compare_digest(given, self.csrf_for(cookie)):
            return None
        return form


def _participant_routes(app: SurveyApp):
    from starlette.concurrency import run_in_threadpool
    from starlette.responses import RedirectResponse

    study = app.study

    async def consent(request):
        return app.render("consent.html", request=request)

    async def start(request):
        form = await app.check_form(request)
        if form is None:
            return app.error(
                request, 403, "This form has expired or came from another site; reload the page."
            )
        if form.get("consent") != "yes":
            return app.error(request, 400, "Please tick the consent box to take part.")
        token = secrets.token_urlsafe(16)
        order = [c.id for c in study.clips]
        secrets.SystemRandom().shuffle(order)
        await run_in_threadpool(app.store.start, token, order)
        return RedirectResponse(f"/p/{token}", status_code=303)

    async def page(request):
        token = request.path_params["token"]
        if not _TOKEN.match(token):
            return app.error(request, 404, "Unknown session link.")
        p = await run_in_threadpool(app.store.participant, token)
        if p is None:
            return app.error(request, 404, "Unknown session link.")
        clip_id = p.next_clip
        if clip_id is None:
            return app.render("done.html", request=request)
        clip = study.clip(clip_id)
        return app.render(
            "clip.html",
            request=request,
            token=token,
            clip=clip,
            position=len(p.answered) + 1,
            total=len(p.order),
        )

    async def answer(request):
        token = request.path_params["token"]
        if not _TOKEN.match(token):
            return app.error(request, 404, "Unknown session link.")
        form = await app.check_form(request)
        if form is None:
            return app.error(
                request, 403, "This form has expired or came from another site; reload the page."
            )
        p = await run_in_threadpool(app.store.participant, token)
        if p is None:
            return app.error(request, 404, "Unknown session link.")
        clip = app.keys.get(str(form.get("clip", "")))
        if clip is None or clip.id not in p.order:
            return app.error(request, 400, "Unknown clip.")
        values, problems = {}, []
        for q in study.questions:
            raw = form.get(q.id)
            if raw is None or raw == "":
                problems.append(f"{q.id}: not answered")
                continue
            try:
                values[q.id] = q.check_value(raw)
            except ValueError as err:
                problems.append(str(err))
        if problems:
            return app.error(
                request, 400, "Every question needs an answer on its scale: " + "; ".join(problems)
            )
        await run_in_threadpool(app.store.submit, token, clip.id, values, n_clips=len(p.order))
        return RedirectResponse(f"/p/{token}", status_code=303)

    return [
        ("/", consent, ["GET"]),
        ("/start", start, ["POST"]),
        ("/p/{token}", page, ["GET"]),
        ("/p/{token}/answer", answer, ["POST"]),
    ]


def _admin_routes(app: SurveyApp):
    from starlette.concurrency import run_in_threadpool
    from starlette.responses import HTMLResponse, RedirectResponse, Response

    def refuse(request):
        return app.error(request, 401, "The admin pages need the admin token (see `videoloop survey serve`).")

    async def admin(request):
        token = request.query_params.get("token")
        if token is not None:
            if not hmac.compare_digest(token.encode(), app.admin_token.encode()):
                return refuse(request)
            response = RedirectResponse("/admin", status_code=303)
            response.set_cookie(
                _ADMIN_COOKIE, app.admin_token, httponly=True, samesite="strict", path="/admin"
            )
            return response
        if not app.is_admin(request):
            return refuse(request)
        progress = await run_in_threadpool(app.store.progress)
        return app.render("admin.html", request=request, progress=progress)

    async def report(request):
        if not app.is_admin(request):
            return refuse(request)

        answers = await run_in_threadpool(app.store.answers)
        result = await run_in_threadpool(analyse, app.study, answers)
        html = await run_in_threadpool(report_html, app.study, result, inline=True)
        return HTMLResponse(html, headers={"Cache-Control": "no-store"})

    async def csv_export(request):
        if not app.is_admin(request):
            return refuse(request)

        answers = await run_in_threadpool(app.store.answers)
        text = answers_csv(app.study, answers)
        return Response(
            text,
            media_type="text/csv; charset=utf-8",
            headers={"Content-Disposition": 'attachment; filename="answers.csv"'},
        )

    return [
        ("/admin", admin, ["GET"]),
        ("/admin/report", report, ["GET"]),
        ("/admin/answers.csv", csv_export, ["GET"]),
    ]


def make_app(folder, *, database=None):
    """The Starlette app serving the study in ``folder``.

    Parameters
    ----------
    folder : str or Path
        A study folder made by :func:`videoloop.survey.create_study`.
    database : str, optional
        A SQLite path or ``postgresql://`` URL (default ``folder/answers.sqlite``).

    Returns
    -------
    starlette.applications.Starlette
        With ``app.state.survey`` the :class:`SurveyApp`.
    """
    from importlib.resources import files

    from starlette.applications import Starlette
    from starlette.responses import FileResponse, Response
    from starlette.routing import Route

    app = SurveyApp(folder, database=database)
    static = files("videoloop.survey") / "templates"
    static_files = {"survey.css": "text/css", "survey.js": "text/javascript"}

    async def media(request):
        m = _MEDIA.match(request.path_params["name"])
        if not m or m.group(1) not in app.keys:
            return app.error(request, 404, "No such file.")
        path = (app.media_dir / request.path_params["name"]).resolve()
        if not path.is_relative_to(app.media_dir) or not path.is_file():
            return app.error(request, 404, "No such file.")
        return FileResponse(
            path, media_type=_MEDIA_TYPES[m.group(2)], headers={"Cache-Control": "private, max-age=3600"}
        )

    async def static_file(request):
        name = request.path_params["name"]
        if name not in static_files:
            return app.error(request, 404, "No such file.")
        return Response((static / name).read_bytes(), media_type=static_files[name])

    async def not_found(request, exc):
        status = getattr(exc, "status_code", 404)
        return app.error(request, status, "Not found." if status == 404 else "Request refused.")

    routes = [Route(p, fn, methods=m) for p, fn, m in _participant_routes(app) + _admin_routes(app)]
    routes += [
        Route("/media/{name:path}", media),
        Route("/static/{name}", static_file),
        Route("/favicon.ico", lambda request: Response(status_code=204)),
    ]
    star = Starlette(routes=routes, exception_handlers={404: not_found, 405: not_found})
    star.state.survey = app

    return _SecurityHeaders(star)


class _SecurityHeaders:
    """ASGI wrapper adding the security headers to every response (``state`` is the app's)."""

    def __init__(self, app):
        self.app = app
        self.state = app.state

    async def __call__(self, scope, receive, send):
        async def send_with_headers(message):
            if message["type"] == "http.response.start":
                headers = list(message.get("headers", []))
                headers += [
                    (b"content-security-policy", _CSP.encode()),
                    (b"x-content-type-options", b"nosniff"),
                    (b"referrer-policy", b"same-origin"),
                    (b"x-frame-options", b"DENY"),
                ]
                if not any(k.lower() == b"cache-control" for k, _ in headers):
                    headers.append((b"cache-control", b"no-store"))
                message = dict(message, headers=headers)
            await send(message)

        await self.app(scope, receive, send_with_headers)


@dataclasses.dataclass(frozen=True)
class ServeConfig:
    """Where and how ``survey serve`` listens.

    Parameters
    ----------
    host : str
        ``127.0.0.1`` unless the lab says otherwise (an IPv6 address works too).
    port : int
        0: any free port.
    database : str, optional
        A SQLite path or ``postgresql://`` URL (default ``STUDY/answers.sqlite``).
    access_log : bool
        Log every request on stderr.
    """

    host: str = "127.0.0.1"
    port: int = 8000
    database: str | None = None
    access_log: bool = False

    def __post_init__(self):
        if not 0 <= self.port <= 65535:
            raise ValueError(f"port: must be 0-65535, got {self.port!r}")


def serve_study(folder, *, config: ServeConfig = ServeConfig(), announce=None) -> None:
    """Serve the study in ``folder`` under uvicorn until interrupted.

    The socket is bound first, so ``announce`` (called with a dict of ``participants``,
    ``admin`` and ``database``) gets the real port when ``config.port`` is 0.

    Raises
    ------
    OutputRefused
        The address cannot be listened on (in use, not this machine's).
    InputUnreadable
        Not a study folder, or a database that cannot be opened or holds another study.
    """
    import socket

    import uvicorn

    app = make_app(folder, database=config.database)
    survey = app.state.survey
    host = config.host
    sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_STREAM)
    try:
        sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        try:
            sock.bind((host, config.port))
        except OSError as err:
            raise OutputRefused(
                f"{host}:{config.port}", f"cannot listen there ({err.strerror or err})"
            ) from None
        shown = f"[{host}]" if ":" in host else host
        base = f"http://{shown}:{sock.getsockname()[1]}"
        if announce is not None:
            announce(
                {
                    "participants": f"{base}/",
                    "admin": f"{base}/admin?token={survey.admin_token}",
                    "database": survey.store._safe_url(),
                }
            )
        log_level = "info" if config.access_log else "warning"
        server_config = uvicorn.Config(app, log_level=log_level, access_log=config.access_log, lifespan="off")
        uvicorn.Server(server_config).run(sockets=[sock])
    finally:
        survey.store.close()
        sock.close()
