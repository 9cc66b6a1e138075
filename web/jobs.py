"""The served task and the work the page starts on it: plans (one at a time, in a
thread, their progress kept for the page to poll) and trials (each in a thread, paused
at a question until the person answers it in the page).

Everything a job writes goes into the session's output folder: the policy file of a
plan, the step log and the summary of a trial.
"""

from __future__ import annotations

import contextlib
import itertools
import json
import queue
import re
import threading
import time
import traceback
from dataclasses import asdict
from pathlib import Path

from ipu.app.planning import PlanRequest, plan_task
from ipu.app.tasks import param_overrides
from ipu.app.trials import trial_summary
from ipu.app.worlds import make_world, true_state
from ipu.compiler import compile_task
from ipu.compiler.check import CheckOptions, check_task
from ipu.dsl import TaskError, TaskErrors, load_prefs_file, load_task_file
from ipu.runtime.documents import JsonLinesLog, atomic_write_bytes
from ipu.runtime.execute import execute
from ipu.runtime.pgi import PGISettings, SettingsError
from ipu.runtime.solvers import SolverRefused
from ipu.runtime.users import answer_choices, answer_places, question_text

from .scene import scene

SERVE_ORIGIN = "<ipu serve -p>"
FILE_NAME = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.-]{0,99}$")


class BadRequest(Exception):
    """(message, field): a request the page must correct; shown beside the field."""

    def __init__(self, message: str, field: str | None = None, hint: str | None = None):
        super().__init__(message)
        self.message, self.field, self.hint = message, field, hint


class Session:
    """One task as ``ipu serve`` was started on it, and the jobs started since."""

    def __init__(self, task_path: str, params: list[str], out_dir: Path):
        self.task_path, self.pairs = str(task_path), list(params)
        self.spec = load_task_file(task_path)       # a missing file: its own message
        self.task_text = Path(task_path).read_text(encoding="utf-8")
        self.overrides = param_overrides(self.pairs, SERVE_ORIGIN)
        self.task = check_task(self.spec, CheckOptions(overrides=self.overrides))
        self.out_dir = Path(out_dir)
        self.plans: dict[int, PlanJob] = {}
        self.trials: dict[int, TrialJob] = {}
        self._ids = itertools.count(_first_free_id(self.out_dir))
        # Planning and a trial's steps (which may replan) take turns: numba's parallel
        # kernels are not to be entered from two threads at once. A trial lets go while
        # it waits for an answer.
        self.busy = threading.Lock()

    @property
    def params(self) -> list[tuple[str, str]]:
        return [(k.strip(), v.strip()) for k, _, v in (p.partition("=") for p in self.pairs)]

    def out_path(self, name: str, field: str = "filename") -> Path:
        """A file of the output folder; BadRequest for a name that would leave it."""
        if not FILE_NAME.match(name or ""):
            raise BadRequest(f"'{name[:100]}' is not a file name ipu writes: use at most 100 "
                             "ASCII letters, digits, '-', '_' and '.' ('-' and '.' not "
                             "first), no folders", field)
        path = (self.out_dir / name).resolve()
        if path.parent != self.out_dir.resolve():
            raise BadRequest("files are saved in the output folder only", "filename")
        return path

    def next_id(self) -> int:
        return next(self._ids)

    def start_plan(self, prefs_name: str | None, settings: PGISettings) -> "PlanJob":
        prefs_path = None
        if prefs_name:
            prefs_path = self.out_path(prefs_name, "prefs")
            if not prefs_path.is_file():
                raise BadRequest(f"no saved preference file '{prefs_name}'", "prefs",
                                 "save the preferences first")
        try:
            settings.validate()
        except SettingsError as exc:
            raise BadRequest(str(exc), "settings", exc.hint) from None
        if not self.busy.acquire(blocking=False):
            raise BadRequest("ipu is busy planning or running a trial's step; try again "
                             "when it is done", "plan")
        job = PlanJob(self, self.next_id(), prefs_path, settings)
        self.plans[job.id] = job
        threading.Thread(target=job.run, name=f"plan-{job.id}", daemon=True).start()
        return job

    def start_trial(self, plan_id: int, world: str, seed: int) -> "TrialJob":
        plan = self.plans.get(plan_id)
        if plan is None or plan.state != "done":
            raise BadRequest("plan first: there is no finished plan to run", "plan")
        if world == "pymunk" and self.task.world is None:
            raise BadRequest(f"task {self.task.name} has no world: section, so it has no "
                             "physical world", "world")
        for other in self.trials.values():       # one person answers one trial at a time
            other.cancel()
        job = TrialJob(self, self.next_id(), plan, world, seed)
        self.trials[job.id] = job
        threading.Thread(target=job.run, name=f"trial-{job.id}", daemon=True).start()
        return job


def _first_free_id(folder: Path) -> int:
    """The first job number no policy-N or trial-N file of the folder uses, so that a
    second session in the same folder keeps the first one's files."""
    used = [int(m.group(1)) for p in folder.glob("*-*.json*")
            if (m := re.match(r"^(?:policy|trial)-(\d+)\.json", p.name))]
    return max(used, default=0) + 1


class PlanJob:
    """Check, compile and plan the task with a saved preference file."""

    def __init__(self, session: Session, job_id: int, prefs_path: Path | None,
                 settings: PGISettings):
        self.session, self.id, self.prefs_path, self.settings = (session, job_id,
                                                                 prefs_path, settings)
        self.state, self.phase, self.error = "running", "checking", None
        self.progress: list[dict] = []
        self.result: dict | None = None
        self.model = self.graph = self.plan = None
        self.started, self.finished = time.monotonic(), None

    def run(self) -> None:
        try:
            self._plan()
            self.state = "done"
        except (TaskError, TaskErrors) as exc:
            first = exc.errors[0] if isinstance(exc, TaskErrors) else exc
            self._fail(first.headline(), first.hint)
        except SolverRefused as exc:
            self._fail(exc.message, exc.hint)
        except Exception as exc:                   # noqa: BLE001 - shown, never raised
            traceback.print_exc()
            self._fail(f"internal error while planning: {type(exc).__name__}: {exc}",
                       "the server's terminal shows the details")
        finally:
            self.finished = time.monotonic()
            self.session.busy.release()

    def _fail(self, message: str, hint: str | None) -> None:
        self.state, self.error = "failed", {"message": message, "hint": hint}

    def _plan(self) -> None:
        s = self.session
        prefs = load_prefs_file(self.prefs_path) if self.prefs_path else None
        task = check_task(s.spec, CheckOptions(overrides=s.overrides, prefs=prefs))
        self.phase = "compiling"
        prefs_text = self.prefs_path.read_text(encoding="utf-8") if self.prefs_path else None
        model = compile_task(task, s.task_text, prefs_text=prefs_text)
        solver = "auto"
        policy = s.out_path(f"policy-{self.id}.json")
        options = {k: v for k, v in asdict(self.settings).items() if k != "objective"}
        request = PlanRequest(s.task_path, solver, options,
                              prefs_path=str(self.prefs_path) if prefs else None)
        self.phase = "planning"
        plan = plan_task(model, task, request, lambda solver: contextlib.nullcontext(
            self._progress if solver.progress_kind == "iterations" else None))
        self.phase = "writing"
        plan.save(policy)
        self.model, self.graph, self.settings = model, plan.graph, plan.settings
        self.plan = plan
        summary = plan.summary(policy.name)
        self.result = {key: summary[key] for key in (
            "solver", "value", "constraint_value", "constraint_rate", "iterations",
            "converged", "notes", "policy")} | {
            "compile_s": round(model.compile_s, 2),
            "plan_s": round(time.monotonic() - self.started, 2),
            "questions": bool(model.is_oracle.any())}

    def policy(self):
        """What a trial follows: the graph, or for an online plan its search."""
        if self.plan.kind != "online":
            return self.graph
        from ipu.runtime.online import OnlineController, settings_of
        return OnlineController(self.model, settings_of(self.plan.document), self.seed)

    @property
    def seed(self) -> int:
        return self.settings.seed

    def _progress(self, iteration, value, cvalue, elapsed) -> None:
        self.progress.append({"iteration": int(iteration), "value": float(value),
                              "constraint_value": None if cvalue is None else float(cvalue),
                              "elapsed": round(float(elapsed), 2)})

    def as_dict(self) -> dict:
        return {"id": self.id, "state": self.state, "phase": self.phase,
                "iterations": self.settings.iterations, "progress": self.progress[-200:],
                "result": self.result, "error": self.error,
                "elapsed": round((self.finished or time.monotonic()) - self.started, 1)}


class TrialCancelled(Exception):
    """A newer trial took the person's attention."""


class WebUser:
    """The person at the page: a question waits as ``pending`` until ``give`` answers
    it (an answer number from 1, or None for "don't know")."""

    def __init__(self, observed, busy: threading.Lock, cancelled: threading.Event):
        self.observed, self.busy, self.pending = observed, busy, None
        self.cancelled = cancelled
        self._answers: queue.Queue = queue.Queue()
        self._asked = 0
        self._taking = threading.Lock()         # two answers to one question: one counts

    def answer(self, model, action: int, world_obs: int) -> int | None:
        if self.cancelled.is_set():
            raise TrialCancelled()
        choices = answer_choices(model, action)
        places = answer_places(model, action, self.observed(), choices)
        self._asked += 1
        self.pending = {"id": self._asked, "text": question_text(model, action),
                        "action": model.describe_action(action),
                        "choices": [{"number": i, "label": model.describe_obs(symbol),
                                     "place": places.get(i)}
                                    for i, (symbol, _) in enumerate(choices, 1)]}
        self.busy.release()                 # others may plan while the person thinks
        try:
            number = self._answers.get()
        finally:
            self.busy.acquire()
            self.pending = None
        if number is TrialCancelled:
            raise TrialCancelled()
        return None if number is None else choices[number - 1][0]

    def give(self, question_id: int, number: int | None) -> None:
        with self._taking:
            asked = self.pending
            if asked is None or asked["id"] != question_id:
                raise BadRequest("that question is no longer asked", "answer")
            if number is not None and not 1 <= number <= len(asked["choices"]):
                raise BadRequest(f"choose an answer from 1 to {len(asked['choices'])}, or "
                                 "don't know", "answer")
            self.pending = None          # taken: a second answer to it is refused
            self._answers.put(number)

    def cancel(self) -> None:
        with self._taking:
            self.pending = None
            self._answers.put(TrialCancelled)


class TrialJob:
    """One trial of a finished plan, in the model or the pymunk world."""

    def __init__(self, session: Session, job_id: int, plan: PlanJob, world: str, seed: int):
        self.session, self.id, self.plan, self.world_kind, self.seed = (session, job_id,
                                                                        plan, world, seed)
        self.state, self.error, self.summary = "running", None, None
        self.steps: list[dict] = []
        self.scenes: list = []
        self.user: WebUser | None = None
        self.cancelled = threading.Event()
        self.log_name = f"trial-{job_id}.jsonl"

    def run(self) -> None:
        model, s = self.plan.model, self.session
        log = None
        s.busy.acquire()
        try:
            if self.cancelled.is_set():
                raise TrialCancelled()
            log = JsonLinesLog(s.out_path(self.log_name))
            world = make_world(self.world_kind, model, true_state(model, "", self.seed),
                               self.seed)
            self.user = WebUser(world.observed, s.busy, self.cancelled)
            self.scenes.append(scene(model, world))

            def on_step(record):
                log.write(record)
                self.steps.append(record)
                self.scenes.append(scene(model, world))

            trial = execute(model, self.plan.policy(), world, self.user, self.plan.settings,
                            self.seed, on_step=on_step)
            self.summary = trial_summary(model, trial, self.world_kind, self.log_name)
            text = json.dumps(self.summary, indent=1, sort_keys=True) + "\n"
            atomic_write_bytes(s.out_path(f"trial-{self.id}.json"), text.encode("utf-8"))
            self.state = "done"
        except TrialCancelled:
            self.state = "cancelled"
        except Exception as exc:                   # noqa: BLE001 - shown, never raised
            traceback.print_exc()
            self.state = "failed"
            self.error = {"message": f"the trial failed: {type(exc).__name__}: {exc}",
                          "hint": "the server's terminal shows the details"}
        finally:
            s.busy.release()
            if log is not None:
                log.close()

    def cancel(self) -> None:
        """Stop the trial at its next question (or before it starts)."""
        if self.state != "running":
            return
        self.cancelled.set()
        self.state = "cancelled"
        if self.user is not None:
            self.user.cancel()

    def as_dict(self) -> dict:
        asking = self.user.pending if self.user and self.state == "running" else None
        return {"id": self.id, "state": "asking" if asking else self.state,
                "world": self.world_kind, "steps": self.steps, "scenes": self.scenes,
                "question": asking,
                "summary": self.summary, "error": self.error, "log": self.log_name}
