"""Online planning: at every step, a belief-tree search from the executor's own
particles (runtime/online_search.py), within a time or a simulation budget.

The planner is a controller of runtime.execute: ``act(belief, t)`` searches from the
tracked belief and returns the action of best mean return at the root among those
legal in every state the belief holds possible. With ``trials_per_step`` the search
runs exactly that many simulations (the same actions on any machine); otherwise it
runs batches until ``time_per_step`` is spent, each batch sized from the rate so far
so that the budget is not overrun by more than a few percent. When not one
simulation fits in the budget, the fallback is the greedy one-step rule (the best
expected immediate reward for the belief), which costs microseconds.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np
from numba import types
from numba.typed import Dict

from . import online_search
from .pgi import SettingsError
from .bound_passes import passes_for
from .reach import horizon_for
from .simulate import oracle_mask

ROLLOUTS = ("blind", "greedy", "random")
MAX_TIME_PER_STEP = 3600.0
MAX_TRIALS_PER_STEP = 100_000_000
SPREAD_SIMULATIONS = 64          # default-policy returns that set the exploration scale
BLIND_SIMULATIONS = 16           # start particles that value each blind action
FIRST_BATCH = 1                  # the rate is not known before one simulation ran
BATCH_SHARE = 0.05               # a batch aims at this share of the step's budget


@dataclass
class OnlineSettings:
    time_per_step: float = 1.0           # seconds of search per step
    trials_per_step: int | None = None   # simulations per step instead (machine-free)
    particles: int = 1000                # the belief's particles between steps
    max_depth: int = 0                   # search depth; 0: where the discount < 1%
    rollout_depth: int = 10_000          # most default-policy steps below the tree
    rollout: str = "blind"               # default policy: blind (the actions in the order
    #                                      of their blind values), greedy (best immediate
    #                                      reward in the state, ties at random) or random
    exploration: float | None = None     # UCB1's constant; None: the returns' spread
    nodes: int = 200_000                 # most tree nodes a step keeps
    seed: int = 0

    def validate(self) -> None:
        if not (math.isfinite(self.time_per_step)
                and 0 < self.time_per_step <= MAX_TIME_PER_STEP):
            raise SettingsError(f"the time per step must be more than 0 and at most "
                                f"{MAX_TIME_PER_STEP:g} seconds, not {self.time_per_step:g}",
                                "e.g. --time-per-step 1")
        if self.trials_per_step is not None and not \
                1 <= self.trials_per_step <= MAX_TRIALS_PER_STEP:
            raise SettingsError(f"the trials per step must be in 1..{MAX_TRIALS_PER_STEP:,}, "
                                f"not {self.trials_per_step}", "e.g. --trials-per-step 2000")
        if not 1 <= self.particles <= 1_000_000:
            raise SettingsError(f"particles must be in 1..1,000,000, not {self.particles}")
        if not 0 <= self.max_depth <= 10_000:
            raise SettingsError(f"the search depth must be in 0..10,000, not {self.max_depth}")
        if self.exploration is not None and not (math.isfinite(self.exploration)
                                                 and self.exploration >= 0):
            raise SettingsError(f"the exploration constant must be a number >= 0, not "
                                f"{self.exploration}")
        if self.rollout not in ROLLOUTS:
            raise SettingsError(f"unknown rollout policy '{self.rollout}'; use "
                                + " or ".join(ROLLOUTS))
        if not 16 <= self.nodes <= 100_000_000:
            raise SettingsError(f"the tree's nodes must be in 16..100,000,000, not "
                                f"{self.nodes}")


@dataclass
class SearchResult:
    action: int
    value: float              # the chosen action's mean return at the root (nan: fallback)
    trials: int
    seconds: float
    nodes: int
    fallback: bool            # the greedy rule chose: no simulation fitted the budget

    def as_dict(self) -> dict:
        return {"trials": self.trials, "seconds": round(self.seconds, 6),
                "value": None if math.isnan(self.value) else self.value,
                "nodes": self.nodes, "fallback": self.fallback}


class NoLegalAction(Exception):
    """No action is legal in every state the belief holds possible."""


class OnlinePlanner:
    """The search of one task with one settings; ``search(S, W, t, seed)``."""

    def __init__(self, model, settings: OnlineSettings, clock=time.perf_counter):
        settings.validate()
        self.model, self.settings, self.clock = model, settings, clock
        self.passes = passes_for(model)
        self.kernels = self.passes.kernel_table
        self.is_oracle = oracle_mask(model)
        self.gamma = float(model.discount)
        self.greedy = settings.rollout != "random"
        self.no_order = np.zeros(0, np.int64)
        n_actions = model.n_actions
        rows = settings.nodes if settings.trials_per_step is None else \
            min(settings.nodes, settings.trials_per_step + 1)
        self.visits = np.zeros(rows)
        self.na = np.zeros((rows, n_actions))
        self.q = np.zeros((rows, n_actions))
        self.used = rows                 # rows the last search wrote (all, before any)
        self._warm_up()

    def _warm_up(self) -> None:
        """Compile (or load) the search's kernels now, so that the first step's clock
        does not run while numba compiles them."""
        S = np.ascontiguousarray(self.model.sample_initial(1, 0), np.int32)
        cum, n_u = np.ones(1), int(self.model.n_uniforms)
        legal = np.ones(self.model.n_actions, np.bool_)
        order = np.zeros(0, np.int64)
        online_search.blind_values(self.kernels, S, cum, self.is_oracle, self.gamma, 0, n_u,
                                   1, 1, True)
        online_search.default_spread(self.kernels, S, cum, self.is_oracle, self.gamma, 0,
                                     n_u, 1, 1, True, order)
        online_search.simulate_batch(
            self.kernels, S, cum, legal, self.is_oracle, int(self.model.n_obs), self.gamma,
            0, n_u, 0, 0, 1, 0, True, order, 1.0, self.visits, self.na, self.q,
            Dict.empty(types.int64, types.int64), np.ones(1, np.int64),
            np.zeros(1, np.int64))

    def depth(self, t: int) -> int:
        m, d = self.model, self.settings.max_depth or horizon_for(self.gamma)
        return max(1, min(d, m.horizon - t)) if m.horizon else max(1, d)

    def search(self, S, W, t: int, seed: int) -> SearchResult:
        started = self.clock()
        S = np.ascontiguousarray(S, np.int32)
        cum = np.cumsum(np.asarray(W, np.float64))
        root_legal = np.array([bool(self.passes._legal_all(S, a))
                               for a in range(self.model.n_actions)])
        if not root_legal.any():
            raise NoLegalAction("no action is legal in every state the belief holds "
                                "possible")
        depth = self.depth(t)
        order = self._order(S, cum, seed, depth)
        c = self.settings.exploration
        if c is None:
            lo, hi = online_search.default_spread(
                self.kernels, S, cum, self.is_oracle, self.gamma, seed, self.model.n_uniforms,
                SPREAD_SIMULATIONS, depth, self.greedy, order)
            # the scale of the returns: their spread, or their size where the default
            # policy returns the same from every particle
            c = max(hi - lo, abs(lo), abs(hi), 1e-6)
        size, fault = np.ones(1, np.int64), np.zeros(1, np.int64)
        # only the rows the last search used: zeroing a whole tree of 200,000 nodes
        # would take a good part of a short step's budget
        self.visits[:self.used] = 0.0
        self.na[:self.used] = 0.0
        self.q[:self.used] = 0.0
        children = Dict.empty(types.int64, types.int64)
        args = (self.kernels, S, cum, root_legal, self.is_oracle, int(self.model.n_obs),
                self.gamma, int(seed), int(self.model.n_uniforms))
        tree = (depth, int(self.settings.rollout_depth), self.greedy, order, float(c),
                self.visits, self.na, self.q, children, size, fault)
        done = self._run(args, tree, started)
        self.used = int(size[0])
        if fault[0]:
            raise self.model.fault_error(int(fault[0]))
        tried = root_legal & (self.na[0] > 0)
        if not tried.any():
            return SearchResult(self._greedy(S, W, root_legal, t, seed), float("nan"), done,
                                self.clock() - started, int(size[0]), True)
        value = np.where(tried, self.q[0], -np.inf)
        a = int(np.argmax(value))
        return SearchResult(a, float(value[a]), done, self.clock() - started,
                            int(size[0]), False)

    def _order(self, S, cum, seed: int, depth: int):
        """The blind default policy's priority list: the actions (not questions) by their
        blind values from this belief, best first; empty for the other policies."""
        if self.settings.rollout != "blind":
            return self.no_order
        values = online_search.blind_values(self.kernels, S, cum, self.is_oracle, self.gamma,
                                            seed, self.model.n_uniforms, BLIND_SIMULATIONS,
                                            depth, True)
        keep = np.flatnonzero(np.isfinite(values))
        return keep[np.argsort(-values[keep], kind="stable")].astype(np.int64)

    def _run(self, args, tree, started: float) -> int:
        """Simulations into the tree: exactly trials_per_step, or batches until the
        time per step is spent. Returns how many ran."""
        budget = self.settings.trials_per_step
        if budget is not None:
            return online_search.simulate_batch(*args, 0, budget, *tree)
        limit = self.settings.time_per_step
        done, batch = 0, FIRST_BATCH
        while True:
            t0 = self.clock()
            if t0 - started >= limit:
                return done
            ran = online_search.simulate_batch(*args, done, batch, *tree)
            done += ran
            if ran < batch:                      # a model fault stopped it
                return done
            now = self.clock()
            per_sim = max((now - t0) / batch, 1e-9)
            # the next batch fits in what is left, and in a share of the budget, so that
            # one slow batch cannot overrun it by much
            batch = int(min(limit - (now - started), BATCH_SHARE * limit) / per_sim)
            if batch < 1:
                return done

    def _greedy(self, S, W, root_legal, t: int, seed: int) -> int:
        """The fallback: the legal action of best expected immediate reward (questions
        only when nothing else is legal)."""
        q = self.passes.expected_rewards(S, np.asarray(W, np.float64), self.model.n_actions,
                                         self.is_oracle, int(seed), int(t),
                                         int(self.model.n_uniforms))
        q = np.where(root_legal, q, -np.inf)
        if np.isfinite(q).any():
            return int(np.argmax(q))
        return int(np.flatnonzero(root_legal)[0])


class OnlineController:
    """The online planner as runtime.execute runs it: a search at every step from the
    tracked belief, the search's figures in each step's record."""

    def __init__(self, model, settings: OnlineSettings, seed: int = 0,
                 clock=time.perf_counter):
        self.planner = OnlinePlanner(model, settings, clock)
        self.model, self.settings, self.seed = model, settings, seed
        self.results: list[SearchResult] = []

    @property
    def particles(self) -> int:
        return self.settings.particles

    def steps(self) -> int:
        """A trial's steps when the task sets no horizon: until the discount weighs less
        than 0.1% (what is left is worth less than that share of a step's reward)."""
        return horizon_for(float(self.model.discount), 1e-3)

    def act(self, belief, t: int) -> tuple[int, dict]:
        from .execute import PolicyStop, _state_text
        S, W = belief.running()
        try:
            result = self.planner.search(S, W, t, self.seed + 7_919 * t)
        except NoLegalAction as exc:
            raise PolicyStop(f"{exc}; {_state_text(self.model, belief)}") from None
        self.results.append(result)
        return result.action, {"layer": t, "node": 0, "replanned": None,
                               "search": result.as_dict()}

    def observe(self, obs, expected: bool, surprise) -> None:
        """Nothing to follow: the next step searches from the updated belief."""


def settings_of(doc: dict, **overrides) -> OnlineSettings:
    """The online settings a policy file records, with the given ones replacing them
    (None leaves a recorded value); SettingsError when they cannot work."""
    recorded = dict(doc["solver"].get("online") or {})
    recorded.update({k: v for k, v in overrides.items() if v is not None})
    if overrides.get("time_per_step") is not None and overrides.get("trials_per_step") is None:
        recorded["trials_per_step"] = None           # a time budget asked for instead
    settings = OnlineSettings(**recorded)
    settings.validate()
    return settings


@dataclass
class OnlineStats:
    """Simulated episodes of the online planner: the statistics of any policy, and the
    search's own figures per step."""

    stats: object                     # runtime.simulate.Stats
    steps: int                        # searches made
    mean_step_s: float
    max_step_s: float
    mean_trials_per_step: float
    fallbacks: int                    # steps the greedy rule chose (no simulation fitted)

    def as_dict(self) -> dict:
        return self.stats.as_dict() | {
            "searches": self.steps, "mean_step_s": self.mean_step_s,
            "max_step_s": self.max_step_s,
            "mean_trials_per_step": self.mean_trials_per_step,
            "fallbacks": self.fallbacks}


def simulate_online(model, settings: OnlineSettings, episodes: int, seed: int,
                    max_steps: int | None = None) -> OnlineStats:
    """``episodes`` trials of the online planner in the task's own model, each from an
    initial state of the prior (seeded as ipu simulate seeds a graph's episodes)."""
    from .execute import ModelWorld, TruthfulUser, execute
    from .passes import STUCK
    from .pgi import PGISettings
    from .simulate import summarize
    S0 = model.sample_initial(episodes, seed + 7919)
    disc, steps = np.zeros(episodes), np.zeros(episodes, np.int64)
    final, kept = np.zeros(episodes, np.int64), np.ones(episodes, np.bool_)
    asked = np.zeros(episodes, np.int64)
    results: list[SearchResult] = []
    for e in range(episodes):
        controller = OnlineController(model, settings, seed + 104_729 * e)
        world = ModelWorld(model, S0[e], seed + 104_729 + e)
        keeps = []
        trial = execute(model, controller, world, TruthfulUser(), PGISettings(
            particles=settings.particles), seed + e, max_steps=max_steps,
            on_step=lambda record: keeps.append(
                bool(model.kernels.constraint(world.state, record["t"] + 1))))
        disc[e], steps[e], asked[e] = trial.discounted_reward, trial.actions, trial.questions
        final[e] = STUCK if trial.stopped else trial.status
        kept[e] = all(keeps)
        results += controller.results
    seconds = np.array([r.seconds for r in results]) if results else np.zeros(1)
    trials = np.array([r.trials for r in results]) if results else np.zeros(1)
    return OnlineStats(summarize(model, disc, steps, final, kept, asked), len(results),
                       float(seconds.mean()), float(seconds.max()), float(trials.mean()),
                       sum(r.fallback for r in results))
