"""The web app of ``ipu serve``: two pages (preferences; plan and run) as static files,
and the JSON routes they call. Every request body is validated here with pydantic
before anything runs; a request the app cannot serve gets 4xx and one message the page
shows beside the field it names, never a traceback.
"""

from __future__ import annotations

import asyncio
import json
import traceback
from pathlib import Path

from pydantic import BaseModel, ConfigDict, Field, ValidationError
from starlette.applications import Starlette
from starlette.exceptions import HTTPException
from starlette.middleware import Middleware
from starlette.requests import Request
from starlette.responses import FileResponse, JSONResponse
from starlette.routing import Mount, Route
from starlette.staticfiles import StaticFiles

from ipu.hardware.strict_json import loads
from ipu.runtime.documents import atomic_write_bytes, strict_json
from ipu.runtime.pgi import PGISettings

from .jobs import BadRequest, Session
from .prefs_form import PrefsForm, check_rows, choices
from .security import MAX_BODY, SameOrigin

STATIC = Path(__file__).with_name("static")
MAX_DEPTH = 16            # nesting of a request body (a preference form needs 3)
BODY_TIMEOUT = 10.0       # s a request body may take to arrive


class Json(JSONResponse):
    """JSON with a value that is not a number (a value nobody measured: NaN, or the
    -inf of a constraint nothing met) sent as null, which JSON can say."""

    def render(self, content) -> bytes:
        return json.dumps(strict_json(content), ensure_ascii=False, allow_nan=False,
                          separators=(",", ":")).encode("utf-8")

WORLDS = ("model", "pymunk")


class SaveRequest(PrefsForm):
    filename: str = Field(min_length=1, max_length=95)


# Every request model is strict: a value of the wrong JSON type is refused, not
# converted (true is not the step 1, "10" is not 10 particles).
class PlanSettings(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    length: int = Field(15, ge=1, le=100)
    width: int = Field(15, ge=1, le=100)
    particles: int = Field(1000, ge=1, le=100_000)
    iterations: int = Field(30, ge=1, le=1000)
    seed: int = Field(0, ge=0, le=2**31 - 1)


class PlanRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    prefs: str | None = Field(None, max_length=100)
    settings: PlanSettings = PlanSettings()


class TrialRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    plan: int = Field(ge=1)
    world: str = "model"
    seed: int = Field(0, ge=0, le=2**31 - 1)


class AnswerRequest(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)

    question: int = Field(ge=1)
    answer: int | None = None      # None: "don't know"


def create_app(session: Session, hosts: set[str]) -> Starlette:
    """The app serving ``session``; ``hosts``: the host:port names it answers to."""

    async def body(request: Request, model: type[BaseModel]):
        raw = await _read_body(request)
        try:
            data = loads(bytes(raw).decode("utf-8") or "{}", MAX_DEPTH,
                         parse_constant=_no_constant)
            return model.model_validate(data)
        except json.JSONDecodeError as exc:
            raise BadRequest(f"the request is not JSON: {exc.msg}") from None
        except ValidationError as exc:
            first = exc.errors()[0]
            where = ".".join(str(p) for p in first["loc"])
            raise BadRequest(f"{where or 'request'}: {first['msg']}", where or None) from None
        except ValueError as exc:                 # not UTF-8, an over-long number
            raise BadRequest(f"the request is not JSON ipu reads: {str(exc)[:100]}") from None

    def verdict(form: PrefsForm, filename: str):
        return check_rows(session.spec, session.overrides, session.params, form.rows,
                          filename)

    async def task_info(request):
        info = choices(session.task)
        info.update({"file": Path(session.task_path).name,
                     "params": dict(session.params), "has_world": session.task.world is not None,
                     "questions": session.task.questions, "out_dir": str(session.out_dir),
                     "saved": sorted(p.name for p in session.out_dir.glob("*.yaml"))})
        return Json(info)

    async def check_prefs(request):
        form = await body(request, PrefsForm)
        return Json(verdict(form, "preferences.yaml").as_dict())

    async def save_prefs(request):
        form = await body(request, SaveRequest)
        name = form.filename if form.filename.endswith(".yaml") else form.filename + ".yaml"
        path = session.out_path(name)
        result = verdict(form, name)
        if result.ok:
            atomic_write_bytes(path, result.text.encode("utf-8"))
        return Json(result.as_dict() | {"saved": name if result.ok else None},
                            status_code=200 if result.ok else 422)

    async def start_plan(request):
        req = await body(request, PlanRequest)
        settings = PGISettings(**req.settings.model_dump())
        job = session.start_plan(req.prefs, settings)
        return Json(job.as_dict(), status_code=202)

    async def plan_status(request):
        job = session.plans.get(request.path_params["job"])
        if job is None:
            raise BadRequest("no such plan", "plan")
        return Json(job.as_dict())

    async def start_trial(request):
        req = await body(request, TrialRequest)
        if req.world not in WORLDS:
            raise BadRequest(f"world: choose {' or '.join(WORLDS)}", "world")
        job = session.start_trial(req.plan, req.world, req.seed)
        return Json(job.as_dict(), status_code=202)

    async def trial_status(request):
        return Json(_trial(request).as_dict())

    async def answer(request):
        job = _trial(request)
        req = await body(request, AnswerRequest)
        if job.user is None:
            raise BadRequest("the trial has not asked anything", "answer")
        job.user.give(req.question, req.answer)
        return Json({"ok": True})

    def _trial(request):
        job = session.trials.get(request.path_params["job"])
        if job is None:
            raise BadRequest("no such trial", "trial")
        return job

    def page(name):
        async def serve(request):
            return FileResponse(STATIC / name, media_type="text/html")
        return serve

    routes = [Route("/", page("prefs.html")), Route("/run", page("run.html")),
              Route("/api/task", task_info),
              Route("/api/prefs/check", check_prefs, methods=["POST"]),
              Route("/api/prefs/save", save_prefs, methods=["POST"]),
              Route("/api/plans", start_plan, methods=["POST"]),
              Route("/api/plans/{job:int}", plan_status),
              Route("/api/trials", start_trial, methods=["POST"]),
              Route("/api/trials/{job:int}", trial_status),
              Route("/api/trials/{job:int}/answer", answer, methods=["POST"]),
              Mount("/static", StaticFiles(directory=STATIC), name="static")]
    handlers = {BadRequest: _bad_request, HTTPException: _http_error, Exception: _internal}
    return Starlette(routes=routes, exception_handlers=handlers,
                     middleware=[Middleware(SameOrigin, hosts=hosts)])


async def _read_body(request: Request) -> bytearray:
    """The body, at most MAX_BODY bytes (counted as it comes: chunked bodies too), within
    BODY_TIMEOUT seconds (a client that stops half way holds nothing for long)."""
    raw = bytearray()
    try:
        async with asyncio.timeout(BODY_TIMEOUT):
            async for chunk in request.stream():
                raw += chunk
                if len(raw) > MAX_BODY:
                    raise BadRequest(f"a request body is at most {MAX_BODY // 1024} KiB")
    except TimeoutError:
        raise BadRequest(f"the request body did not arrive within {BODY_TIMEOUT:g} s") \
            from None
    return raw


def _no_constant(name: str):
    raise ValueError(f"{name} is not a JSON number")


def _error(status: int, message: str, field: str | None = None, hint: str | None = None):
    return Json({"error": {"message": message, "field": field, "hint": hint}},
                        status_code=status)


async def _bad_request(request, exc: BadRequest):
    return _error(400, exc.message, exc.field, exc.hint)


async def _http_error(request, exc: HTTPException):
    words = {404: "no such page", 405: "this address does not take that method"}
    return _error(exc.status_code, words.get(exc.status_code, str(exc.detail)))


async def _internal(request, exc: Exception):
    traceback.print_exception(exc)
    return _error(500, f"internal error: {type(exc).__name__}",
                  hint="the server's terminal shows the details")
