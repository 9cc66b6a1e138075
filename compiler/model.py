"""The compiled Model: generated numba kernels plus plain-Python helpers around them.

>>> from ipu.dsl import load_task_file
>>> from ipu.compiler import check_task, compile_task
>>> task = check_task(load_task_file("tasks/tiger.yaml"))          # doctest: +SKIP
>>> model = compile_task(task, open("tasks/tiger.yaml").read())     # doctest: +SKIP
>>> s = model.sample_initial(4, seed=0)                              # doctest: +SKIP
>>> nxt, obs, reward, status = model.step_batch(s, 0, model.uniforms(4, seed=1))  # doctest: +SKIP

The runtime reaches the kernels as ``model.kernels.step`` etc. (docs/internals.md, "The
compiled Model"); they can be called from other njit code.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ipu.dsl.source import Span

from . import ir
from .cache import Entry, canonical, cache_root, scratch_root, task_hash
from .codegen import Fault, generate, prior_tables
from .layout import STATUS_NAMES, Layout, build_layout
from .start import conditioned_sample
from .observations import Alphabet, build_alphabet, symbol_names

PRIOR_TOLERANCE = 1e-6


def compile_task(task: ir.TaskIR, spec_text: str | None = None, params: dict | None = None, *,
                 prefs_text: str | None = None, cache_dir: str | Path | None = None,
                 warm: bool = True) -> "Model":
    """Compile a checked task to a Model, through the kernel cache.

    ``spec_text`` is the task file's text (read from ``task.file`` when omitted),
    ``params`` the parameter values it was checked with (default: those in the IR),
    ``prefs_text`` the preference file's text if one was used. A second compile of the
    same task skips code generation and numba compilation (``model.cache_hit``).
    ``warm`` compiles (or loads) every kernel now rather than at first call.
    Raises CheckError for what kernels cannot represent, with the span of the construct.
    """
    start = time.perf_counter()
    layout, alphabet = build_layout(task), build_alphabet(task)
    spec_text = spec_text if spec_text is not None else _read(task.file)
    digest = hash_of(task, spec_text, params, prefs_text)
    root = Path(cache_dir) if cache_dir else cache_root()
    try:
        entry, meta, kernels, hit = _build(Entry(digest, root), task, layout, alphabet,
                                           spec_text, warm)
        cache_note = None
    except OSError as exc:
        entry, meta, kernels, hit = _build(Entry(digest, scratch_root()), task, layout,
                                           alphabet, spec_text, warm)
        cache_note = (f"the cache folder {root} cannot be used ({exc.strerror or exc}), so "
                      "the task was compiled into a temporary folder; set IPU_CACHE_DIR to a "
                      "writable folder to keep compiled tasks")
    faults = [_fault_from_json(f, meta, task) for f in meta["faults"]]
    model = Model(kernels, task, layout, alphabet, digest, str(entry.kernels),
                  int(meta["n_uniforms"]), faults)
    model.compile_s, model.cache_hit = time.perf_counter() - start, hit
    model.cache_note = cache_note
    return model


def _build(entry: Entry, task, layout, alphabet, spec_text, warm):
    """(entry, meta, kernels, hit): the entry's kernels, generated first when missing."""
    with entry.locked():
        meta = entry.valid_meta()
        hit = meta is not None
        if not hit:
            sources = {task.file: spec_text or ""}
            gen = generate(task, layout, alphabet, sources)
            meta = entry.write(gen.source, {"task": task.name, "task_file": task.file,
                                            "n_uniforms": gen.n_uniforms,
                                            "faults": [_fault_json(f) for f in gen.faults]})
        return entry, meta, _load(entry, warm), hit


def hash_of(task: ir.TaskIR, spec_text: str | None, params: dict | None = None,
            prefs_text: str | None = None) -> str:
    """The task hash compile_task gives this task (see cache.task_hash). The IR of the
    constraints is part of it, so that preferences change it even when their text is
    not given; without the task text, the whole IR stands in for it."""
    params = params if params is not None else {k: p.value for k, p in task.params.items()}
    extra = {"constraints": task.constraints,
             "imported": [text for _, text in task.imported],
             "ir": canonical(task) if spec_text is None else None}
    return task_hash(spec_text or "", params, prefs_text, canonical(extra))


def is_compiled(task: ir.TaskIR, spec_text: str | None, cache_dir=None, **kw) -> bool:
    """Whether the cache holds a valid entry for this task (a compile would be a hit)."""
    entry = Entry(hash_of(task, spec_text, **kw), Path(cache_dir) if cache_dir else cache_root())
    return entry.valid_meta() is not None


def _read(path: str) -> str | None:
    try:
        return Path(path).read_text(encoding="utf-8")
    except OSError:
        return None


def _load(entry: Entry, warm: bool):
    """Import the kernels and compile them; a broken numba cache (truncated files: the
    unpickling fails) is dropped once. Numba's own errors are bugs of codegen: raised."""
    from numba.core.errors import NumbaError
    kernels = entry.load()
    try:
        if warm:
            warm_up(kernels)
        return kernels
    except NumbaError:
        raise
    except Exception:
        entry.drop_numba_cache()
        kernels = entry.load(fresh=True)
        if warm:
            warm_up(kernels)
        return kernels


def warm_up(k) -> None:
    """Call every kernel once with the argument types the runtime uses, so numba
    compiles (or loads from its cache) each of them now."""
    size, n_u = k.SIZE, k.N_UNIFORMS
    s, out = np.zeros(size, np.int32), np.zeros(size, np.int32)
    k.sample_initial(s, np.full(max(k.N_SLOTS, 1), 0.5), k.PRIOR_VALUES, k.PRIOR_CUM,
                     k.PRIOR_LEN)
    k.legal(s, 0)
    k.legal_all(s, np.zeros(k.N_ACTIONS, np.bool_))
    k.step(s, 0, out, np.full(n_u, 0.5))
    k.obs_likelihood(s, 0, out, 0)
    k.constraint(s, 0)
    k.goal(s)
    k.risk(s)
    states, outs = np.zeros((2, size), np.int32), np.zeros((2, size), np.int32)
    u2 = np.full((2, n_u), 0.5)
    obs, rew, st = np.zeros(2, np.int64), np.zeros(2), np.zeros(2, np.int64)
    k.sample_many(states, np.full((2, max(k.N_SLOTS, 1)), 0.5), k.PRIOR_VALUES, k.PRIOR_CUM,
                  k.PRIOR_LEN)
    k.step_many(states, 0, outs, u2, obs, rew, st)
    # step_each compiles at its first use (it costs as much as step_many).


KERNEL_NAMES = ("legal", "legal_all", "step", "obs_likelihood", "constraint", "goal", "risk",
                "sample_initial", "sample_many", "step_many")      # compiled by warm_up


def _fault_json(f: Fault):
    s = f.span
    return [f.message, None if s is None else [s.file, s.line, s.col, s.end_line, s.end_col]]


def _fault_from_json(item, meta, task) -> Fault:
    message, span = item
    if span is None:
        return Fault(message, None)
    file = task.file if span[0] == meta.get("task_file") else span[0]
    return Fault(message, Span(file, *span[1:]))


class ModelFault(Exception):
    """A kernel reported a model fault (a value outside its domain, a division by 0)."""

    def __init__(self, fault: Fault, status: int):
        where = f"{fault.span}: " if fault.span else ""
        super().__init__(f"{where}{fault.message}")
        self.fault, self.status = fault, status


@dataclass
class Model:
    """A compiled task: ``kernels`` (the generated module) and what people need around it."""

    kernels: object
    task: ir.TaskIR
    layout: Layout
    alphabet: Alphabet
    task_hash: str
    source_path: str
    n_uniforms: int
    faults: list[Fault]
    compile_s: float = 0.0
    cache_hit: bool = False
    cache_note: str | None = None        # why the cache folder was not used
    prior_values: np.ndarray = field(default=None, repr=False)
    prior_cum: np.ndarray = field(default=None, repr=False)
    prior_len: np.ndarray = field(default=None, repr=False)

    def __post_init__(self):
        if self.prior_values is None:
            k = self.kernels
            self.prior_values, self.prior_cum, self.prior_len = (
                np.array(k.PRIOR_VALUES), np.array(k.PRIOR_CUM), np.array(k.PRIOR_LEN))
        self.action_names = [g.name for g in self.task.ground_actions]
        self.obs_names = symbol_names(self.task, self.alphabet)
        # What the planners ask besides the kernels (runtime/pgi.py, simulate.py).
        self.has_goal = self.task.goal is not None
        self.is_oracle = np.array([self.task.actions[g.schema].oracle is not None
                                   for g in self.task.ground_actions], np.bool_)

    # ------------------------------------------------------------ sizes

    @property
    def state_size(self) -> int:
        return self.layout.size

    @property
    def hidden_slots(self) -> list[int]:
        """State slots the robot cannot see at the start (hidden or unobservable)."""
        types = self.task.types
        return [i for i, (obj, prop) in enumerate(self.layout.slots)
                if types[self.task.objects[obj].type_name].prop(prop).observability
                != "observable"]

    @property
    def n_actions(self) -> int:
        return len(self.task.ground_actions)

    @property
    def n_obs(self) -> int:
        return self.alphabet.size

    @property
    def discount(self) -> float:
        return self.task.discount

    @property
    def horizon(self) -> int | None:
        return self.task.horizon

    @property
    def questions(self) -> int:
        return self.task.questions

    # ------------------------------------------------------------ batches

    def uniforms(self, n: int, seed: int, width: int | None = None) -> np.ndarray:
        """n rows of uniform numbers for `step_batch` (PCG64, reproducible)."""
        rng = np.random.Generator(np.random.PCG64(seed))
        return rng.random((n, self.n_uniforms if width is None else width))

    def sample_initial(self, n: int, seed: int) -> np.ndarray:
        """n particles of the initial belief, int32[n, state_size]: the priors,
        conditioned on the task's start conditions."""
        return conditioned_sample(n, seed, len(self.layout.slots), self._sample,
                                  self._starts_many, self.task)

    def _sample(self, u) -> np.ndarray:
        out = np.zeros((u.shape[0], self.state_size), np.int32)
        self.kernels.sample_many(out, np.ascontiguousarray(u), self.prior_values,
                                 self.prior_cum, self.prior_len)
        return out

    def _starts_many(self, states) -> np.ndarray:
        ok = np.zeros(states.shape[0], np.bool_)
        self.kernels.starts_many(np.ascontiguousarray(states, np.int32), ok)
        return ok

    def starts(self, s) -> bool:
        """Whether s meets the start conditions (always, for a task without any)."""
        return not self.task.start or bool(self.kernels.starts(np.asarray(s, np.int32)))

    def step_batch(self, states, a, u):
        """Step every particle with action a (an int, or one per particle).
        Returns (next int32[B, S], obs int64[B], reward float64[B], status int64[B])."""
        states = np.ascontiguousarray(states, np.int32)
        u = np.ascontiguousarray(u, np.float64)
        n = states.shape[0]
        out = np.empty_like(states)
        obs, rew, status = np.zeros(n, np.int64), np.zeros(n), np.zeros(n, np.int64)
        if np.ndim(a) == 0:
            self.kernels.step_many(states, int(a), out, u, obs, rew, status)
        else:
            acts = np.ascontiguousarray(a, np.int64)
            self.kernels.step_each(states, acts, out, u, obs, rew, status)
        return out, obs, rew, status

    def legal_mask(self, s) -> np.ndarray:
        """bool[n_actions]; raises ModelFault when a precondition faults."""
        mask = np.zeros(self.n_actions, np.bool_)
        code = self.kernels.legal_all(np.ascontiguousarray(s, np.int32), mask)
        if code < 0:
            raise self.fault_error(code)
        return mask

    # ------------------------------------------------------------ faults

    def fault(self, status: int) -> Fault:
        """The fault a negative status (or likelihood) stands for."""
        fid = -1 - int(status)
        if not 0 <= fid < len(self.faults):
            raise ValueError(f"{status} is not a fault status of this model")
        return self.faults[fid]

    def fault_error(self, status: int) -> ModelFault:
        """The ModelFault to raise for a negative status, with its task span."""
        return ModelFault(self.fault(status), int(status))

    def fault_message(self, status: int) -> str:
        f = self.fault(status)
        return f"{f.span}: {f.message}" if f.span else f.message

    def explain_fault(self, s, a: int, u) -> str:
        """The reference interpreter's own message for a step that faults (exact values)."""
        from .evaluate import EvalError
        from .interpret import Interpreter
        try:
            Interpreter(self.task).step([int(v) for v in s], int(a), list(u))
        except EvalError as err:
            return f"{err.span}: {err.message}" if err.span else err.message
        return "the reference interpreter finds no fault in this step"

    # ------------------------------------------------------------ for people

    def describe_state(self, s) -> str:
        parts = []
        for slot, (obj, prop) in enumerate(self.layout.slots):
            parts.append(f"{self.layout.names[slot]}={self._value_name(obj, prop, s[slot])}")
        lay = self.layout
        status = int(s[lay.status])
        status_name = STATUS_NAMES[status] if 0 <= status < 4 else self.fault_message(status)
        parts += [f"t={int(s[lay.t])}", f"questions_left={int(s[lay.questions])}",
                  f"status={status_name}"]
        return " ".join(parts)

    def describe_action(self, a: int) -> str:
        return self.action_names[int(a)]

    def describe_obs(self, o: int) -> str:
        return self.obs_names[int(o)]

    def _value_name(self, obj: int, prop: str, v) -> str:
        ty = self.task.types[self.task.objects[obj].type_name].prop(prop).ty
        if ty.kind == "enum":
            return self.task.enums[ty.name][int(v)]
        if ty.kind == "bool":
            return "true" if v else "false"
        return str(int(v))

    # ------------------------------------------------------------ knowledge

    def prior_tables(self):
        """(values int32[slots, w], cumulative float64[slots, w], count int64[slots])."""
        return self.prior_values.copy(), self.prior_cum.copy(), self.prior_len.copy()

    def with_knowledge(self, marginals: dict) -> "Model":
        """A Model whose initial belief takes these marginals: (object name, property)
        -> {value: probability}; values may be ints, bools or enum value names."""
        priors = [list(self.task.objects[o].priors[p]) for o, p in self.layout.slots]
        by_name = {o.name: o for o in self.task.objects}
        for (name, prop), dist in marginals.items():
            obj = by_name.get(name)
            if obj is None or (obj.index, prop) not in self.layout._index:
                raise ValueError(f"{name}.{prop} is not a property in the state")
            slot = self.layout.slot(obj.index, prop)
            priors[slot] = self._marginal(obj, prop, dist)
        task = replace(self.task, objects=[
            replace(o, priors={**o.priors, **{p: tuple(priors[self.layout.slot(o.index, p)])
                                              for p in o.priors}})
            for o in self.task.objects])
        values, cum, lens = prior_tables(task, self.layout)
        return replace(self, task=task, prior_values=np.array(values, np.int32),
                       prior_cum=np.array(cum, np.float64), prior_len=np.array(lens, np.int64))

    def _marginal(self, obj: ir.ObjectDecl, prop: str, dist: dict):
        lo, hi = obj.domains[prop]
        ty = self.task.types[obj.type_name].prop(prop).ty
        pairs = []
        for value, p in dist.items():
            v = self.task.enums[ty.name].index(value) if isinstance(value, str) and \
                ty.kind == "enum" and value in self.task.enums[ty.name] else value
            if isinstance(v, str) or not lo <= int(v) <= hi:
                raise ValueError(f"{obj.name}.{prop} cannot be {value!r} (domain {lo}..{hi})")
            if not (math.isfinite(p) and p >= 0):
                raise ValueError(f"probability {p} of {obj.name}.{prop} = {value!r}")
            pairs.append((int(v), float(p)))
        total = sum(p for _, p in pairs)
        if abs(total - 1.0) > PRIOR_TOLERANCE:
            raise ValueError(f"the marginal of {obj.name}.{prop} sums to {total:g}, not 1")
        return sorted((v, p) for v, p in pairs if p > 0)

    def __repr__(self) -> str:
        return (f"Model({self.task.name}: {self.state_size} slots, {self.n_actions} actions, "
                f"{self.n_obs} observations, hash {self.task_hash[:12]})")


__all__ = ["Model", "ModelFault", "compile_task", "hash_of", "is_compiled", "warm_up",
           "KERNEL_NAMES"]
