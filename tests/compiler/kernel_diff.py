"""Kernels against the reference interpreter, transition by transition.

A `Pair` holds one compiled task and its interpreter. `Walk` follows random legal walks
from sampled initial states (the interpreter's states are the walk; the kernels must
reproduce every one of them) and compares, at each step: the next state, observation,
reward and status, the legal mask, the constraint value, and obs_likelihood of every
symbol. Everything must agree exactly (same floats, bit for bit).
"""

from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ipu.compiler import CheckOptions, check_task, compile_task
from ipu.compiler.evaluate import EvalError, evaluate
from ipu.compiler.interpret import Interpreter
from ipu.dsl import load_task_file
from ipu.dsl.source import Span

ROOT = Path(__file__).resolve().parents[2]
TASKS = ROOT / "tasks"

# (id, task file, parameters): the settings the differential tests cover.
CONFIGS = [
    ("box3", "tasks/box_stacking.yaml", {"boxes": "3"}),
    ("box6", "tasks/box_stacking.yaml", {"boxes": "6"}),
    ("box_foundation", "tasks/box_stacking.yaml", {"setting": "foundation", "boxes": "5"}),
    ("box_weights", "tasks/box_stacking.yaml", {"setting": "weights", "cells": "3"}),
    ("box_asking", "tasks/box_stacking.yaml", {"boxes": "4", "height_limit": "1", "questions": "2",
                                         "answer_reliability": "0.8"}),
    ("tiger", "tasks/tiger.yaml", {}),
    ("rock44", "tasks/rock_sample.yaml", {"n": "4", "k": "4"}),
    ("rock78", "tasks/rock_sample.yaml", {"n": "7", "k": "8"}),
    ("bookshelf", "tasks/bookshelf.yaml", {}),
]
# Task files the list above does not cover, with their default parameters (check_model
# runs on every shipped task).
CONFIGS += [(f"default:{p.stem}", f"tasks/{p.name}", {}) for p in sorted(TASKS.glob("*.yaml"))
            if f"tasks/{p.name}" not in {c[1] for c in CONFIGS}]
# Not shipped tasks: the expression semantics and faults every back end must share, and
# names and docs chosen to break a careless code generator.
CONFIGS.append(("arithmetic", "tests/compiler/tasks/arithmetic.yaml", {}))
CONFIGS.append(("hostile", "tests/compiler/tasks/hostile.yaml", {}))
CONFIG_IDS = [c[0] for c in CONFIGS]
DIFFERENTIAL_IDS = [c[0] for c in CONFIGS if not c[0].startswith("default:")]
BY_ID = {c[0]: c for c in CONFIGS}

# Uniform numbers that sit on the edges of the shipped tasks' cumulative sums, where a
# `<` written as `<=` or a sum added in another order would show.
EDGES = [0.0, 0.5, 0.25, 0.75, 0.15, 0.85, 0.1, 0.9, 0.2, 0.8, 1 / 3, 2 / 3,
         np.nextafter(0.5, 0.0), np.nextafter(0.85, 0.0), np.nextafter(0.85, 1.0),
         np.nextafter(1.0, 0.0)]


def check_config(config_id: str):
    _, name, params = BY_ID[config_id]
    span = Span("<test>", 1, 1, 1, 2)
    spec = load_task_file(ROOT / name)
    return check_task(spec, CheckOptions(overrides={k: (v, span) for k, v in params.items()}))


def is_cached(config_id: str, cache_dir) -> bool:
    """Whether the cache holds a valid entry for this configuration already."""
    from ipu.compiler.model import is_compiled
    text = (ROOT / BY_ID[config_id][1]).read_text()
    return is_compiled(check_config(config_id), text, cache_dir)


@dataclass
class Pair:
    task: object
    model: object
    interp: Interpreter = field(init=False)

    def __post_init__(self):
        self.interp = Interpreter(self.task)
        self.k = self.model.kernels

    @classmethod
    def of(cls, config_id: str, cache_dir) -> "Pair":
        task = check_config(config_id)
        text = (ROOT / BY_ID[config_id][1]).read_text()
        return cls(task, compile_task(task, text, cache_dir=cache_dir))

    # ------------------------------------------------------------ comparisons

    def initial(self, u) -> list[int]:
        want = self.interp.sample_initial(u)
        got = np.zeros(self.model.state_size, np.int32)
        self.k.sample_initial(got, np.asarray(u, np.float64), self.model.prior_values,
                              self.model.prior_cum, self.model.prior_len)
        assert got.tolist() == want, f"sample_initial differs for u={list(u)}"
        return want

    def legal_mask(self, s, check=None) -> np.ndarray:
        """The kernel's legal mask; the interpreter verifies the actions in `check`
        (None: every action) against it and against the single `legal` kernel."""
        arr = np.asarray(s, np.int32)
        mask = np.zeros(self.model.n_actions, np.bool_)
        assert self.k.legal_all(arr, mask) == 0
        for a in range(self.model.n_actions) if check is None else check:
            want = self.interp.legal(s, a)
            assert bool(mask[a]) == want, self.explain(s, a, "legal_all", mask[a], want)
            assert bool(self.k.legal(arr, a)) == want, self.explain(s, a, "legal", not want, want)
        return mask

    def step(self, s, a: int, u) -> tuple[list[int], int]:
        arr, out = np.asarray(s, np.int32), np.zeros(self.model.state_size, np.int32)
        obs, reward, status = self.k.step(arr, a, out, np.asarray(u, np.float64))
        try:
            want = self.interp.step(s, a, list(u))
        except (EvalError, ValueError, ZeroDivisionError, OverflowError) as err:
            assert status < 0, f"{self.where(s, a, u)}: the interpreter faults ({err}), " \
                               f"the kernel returns status {status}"
            return None, status
        got = (out.tolist(), int(obs), float(reward), int(status))
        expect = (want.state, want.obs, float(want.reward), want.status)
        assert got[0] == expect[0], self.diff_states(s, a, u, got[0], expect[0])
        assert got[1:] == expect[1:], f"{self.where(s, a, u)}: (obs, reward, status) " \
                                      f"kernel {got[1:]} interpreter {expect[1:]}"
        assert _same_float(reward, want.reward)
        return want.state, want.status

    def likelihoods(self, s, a: int, s_next) -> None:
        arr, nxt = np.asarray(s, np.int32), np.asarray(s_next, np.int32)
        for o in range(self.model.n_obs):
            want = self.interp.obs_likelihood(s, a, s_next, o)
            got = self.k.obs_likelihood(arr, a, nxt, o)
            assert _same_float(got, want), \
                f"{self.where(s, a, None)}: P(o={o}) kernel {got!r} interpreter {want!r}"

    def predicates(self, s) -> None:
        """constraint (at the state's time and others), goal and risk."""
        arr = np.asarray(s, np.int32)
        for t in {s[self.interp.layout.t], 0, 3}:
            assert bool(self.k.constraint(arr, t)) == self.interp.constraint(s, t), \
                f"constraint(t={t}) differs in {self.model.describe_state(arr)}"
        env = self.interp.env(s)
        goal = self.task.goal is not None and bool(evaluate(self.task.goal, env))
        risk = any(bool(evaluate(r, env)) for r in self.task.risk)
        assert (bool(self.k.goal(arr)), bool(self.k.risk(arr))) == (goal, risk), \
            f"goal/risk differ in {self.model.describe_state(arr)}"

    # ------------------------------------------------------------ messages

    def where(self, s, a, u) -> str:
        arr = np.asarray(s, np.int32)
        with_u = f" with u={list(u)}" if u is not None else ""
        return (f"{self.task.name}: {self.model.describe_action(a)} in "
                f"[{self.model.describe_state(arr)}]{with_u}")

    def explain(self, s, a, what, got, want) -> str:
        return f"{self.where(s, a, None)}: {what} kernel {bool(got)} interpreter {want}"

    def diff_states(self, s, a, u, got, want) -> str:
        names = self.interp.layout.names
        diffs = [f"{names[i]}: kernel {g} interpreter {w}"
                 for i, (g, w) in enumerate(zip(got, want)) if g != w]
        return f"{self.where(s, a, u)}: next states differ: " + "; ".join(diffs)


def _same_float(a, b) -> bool:
    a, b = float(a), float(b)
    return (math.isnan(a) and math.isnan(b)) or (a == b and math.copysign(1, a) ==
                                                  math.copysign(1, b))


class Walk:
    """Random legal walks: the interpreter drives, the kernels must follow.

    ``choice(n)`` picks one of n legal actions and ``uniforms(k)`` gives k numbers; a
    hypothesis test draws both, the slow test a numpy generator. Every
    ``mask_every``-th state has its full legal mask and likelihoods compared.
    """

    def __init__(self, pair: Pair, choice, uniforms, mask_every: int = 1):
        self.pair, self.choice, self.uniforms = pair, choice, uniforms
        self.mask_every = mask_every
        self.transitions = 0

    def run(self, steps: int) -> int:
        pair, n_slots = self.pair, len(self.pair.interp.layout.slots)
        s = pair.initial(self.uniforms(n_slots))
        n_actions = pair.model.n_actions
        for i in range(steps):
            full = i % self.mask_every == 0
            mask = pair.legal_mask(s, None if full else ())
            legal = np.flatnonzero(mask)
            if len(legal) == 0:                    # a dead end: the interpreter agrees
                pair.legal_mask(s)
                s = pair.initial(self.uniforms(n_slots))
                continue
            a = int(legal[self.choice(len(legal))])
            if not full:                           # the chosen action and one other
                pair.legal_mask(s, [a, (a + 1 + i) % n_actions])
            pair.predicates(s)
            nxt, status = pair.step(s, a, self.uniforms(pair.model.n_uniforms))
            self.transitions += 1
            if nxt is None:                        # a model fault, reported by both
                s = pair.initial(self.uniforms(n_slots))
                continue
            if full:
                pair.likelihoods(s, a, nxt)
            s = nxt if status == 0 else pair.initial(self.uniforms(n_slots))
        return self.transitions


def numpy_walk(pair: Pair, seed: int, transitions: int, mask_every: int, edge_rate=0.2):
    """The slow test's driver: numpy's PCG64, with edge values mixed into the uniforms."""
    rng = np.random.Generator(np.random.PCG64(seed))

    def uniforms(k):
        u = rng.random(k)
        edges = rng.random(k) < edge_rate
        u[edges] = rng.choice(EDGES, size=int(edges.sum()))
        return u.tolist()

    walk = Walk(pair, lambda n: int(rng.integers(n)), uniforms, mask_every)
    while walk.transitions < transitions:
        walk.run(200)
    return walk.transitions


if __name__ == "__main__":            # conftest compiles configurations in the background
    Pair.of(sys.argv[1], sys.argv[2])
