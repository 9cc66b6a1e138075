"""ipu's online planner beside its peers at the same time per step, in one run: pomdp_py's
POMCP (Tiger, RockSample(7,8), (11,11)) and DESPOT's own C++ release (RockSample(11,11),
(15,15)), one process at a time, one markdown table.

    .venv/bin/pip install -e '.[bench]'                        # pomdp-py
    git clone https://github.com/AdaCompNUS/despot.git despot-src
    .venv/bin/python bench/bench_online_peers.py --despot-src despot-src \\
        [--only ipu:rs78 pomcp:tiger despot:rs1515 ...] [--episodes 200]
        [--tiger-episodes N] [--time-per-step 1.0] [--seed 0] [--steps 90]
        [--tiger-steps 60] [--clock cpu|wall] [--cache DIR] [--jsonl FILE]

DESPOT is built from the given source folder with cmake (Release, only its
rock_sample example) into a cache folder outside the repository (default
~/.cache/ipu-bench/despot-<hash of the source>), once; without --despot-src its rows are
left out. Nothing of DESPOT's is part of ipu.

The same model on every side. RockSample: the layouts of tasks/rock_sample.yaml (read
from it), the rover starting at (0, n // 2), +10 at the east exit, +-10 a sample, -100
for sampling where there is no rock and for a move off the grid to the north, south or
west (the rover stays), the sensor's half-efficiency distance 20, discount 0.95. DESPOT
gets the layout as a map file (its -m option): its own generator would place
RockSample(15,15)'s rocks at random. pomdp_py's RockSample gives 0 for an empty sample;
here its reward model is subclassed to give -100 as the others do; its planner never
tries a move off the grid (its action set leaves them out), so that penalty never
arises for it. Tiger: listening 0.85 right and costing 1, +10 / -100, the tiger placed
again after a door opens (ipu's tasks/tiger.yaml and pomdp_py's TigerProblem).

Every episode is at most --steps actions (--tiger-steps for Tiger, which has no end),
its value the discounted sum of its rewards; each row's value is the mean over its
episodes +- 1.96 standard errors.

The time per step. DESPOT budgets its search in process CPU time (clock()); on a
machine shared with other work a wall-clock budget would give a solver less
computation the busier the machine is while its row runs. With --clock cpu (the
default) ipu's search and pomdp_py's are given the same CPU-time budget: ipu's
OnlineController through its clock argument, pomdp_py's POMCP through the clock its
planning_time is read from. --clock wall leaves both on the wall clock, DESPOT still on
its own. Each row reports the search's seconds per step as measured around each call
(CPU mean / max and wall mean); for DESPOT the CPU figure is its own count (the time its
trials took, what its budget limits) and the wall figure its Search() call's.

Settings: ipu's online planner at its defaults (1,000 particles, the blind default
policy, the exploration constant from the returns' spread, depth until the discount
falls below 1%); pomdp_py's POMCP with its examples' depth and exploration constant
(Tiger: depth 3, c = 50; RockSample: depth 30, c = 5, one initial visit), 1,000
particles, random rollouts among its valid actions; DESPOT's rock_sample at its
defaults (500 scenarios, depth 90, no regularisation, its default bounds: the MDP
upper bound and the "go east" lower bound).
"""

from __future__ import annotations

import argparse
import ast
import contextlib
import hashlib
import io
import json
import math
import os
import random
import re
import statistics
import subprocess
import sys
import time
import types
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
GAMMA = 0.95
PROBLEMS = {
    "tiger": ("Tiger", None),
    "rs78": ("RockSample(7,8)", (7, 8)),
    "rs1111": ("RockSample(11,11)", (11, 11)),
    "rs1515": ("RockSample(15,15)", (15, 15)),
}
DEFAULT_ROWS = ["ipu:tiger", "pomcp:tiger", "ipu:rs78", "pomcp:rs78", "ipu:rs1111",
                "pomcp:rs1111", "despot:rs1111", "ipu:rs1515", "despot:rs1515"]


def interval(values) -> tuple[float, float]:
    mean = statistics.fmean(values)
    half = 1.96 * statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else 0
    return mean, half


def layout(n: int, k: int) -> tuple[tuple[int, int], list[tuple[int, int]]]:
    """The start cell and rock cells (x, y) of tasks/rock_sample.yaml's (n, k) layout."""
    doc = yaml.safe_load((ROOT / "tasks" / "rock_sample.yaml").read_text())
    group = doc["objects"][f"rs{n}_{k}"]

    def column(expr: str) -> list[int]:
        return ast.literal_eval(expr.strip().removesuffix("[i]"))
    xs, ys = column(group["x"]), column(group["y"])
    assert len(xs) == len(ys) == k
    return (0, n // 2), list(zip(xs, ys))


def timing(search_cpu, search_wall) -> dict:
    return {"cpu_mean": statistics.fmean(search_cpu), "cpu_max": max(search_cpu),
            "wall_mean": statistics.fmean(search_wall), "wall_max": max(search_wall)}


# ---------------------------------------------------------------- ipu


def ipu_row(key: str, args) -> dict:
    from ipu.runtime import online
    from ipu.runtime.online import OnlineSettings, simulate_online
    from ipu.testing import load
    name, nk = PROBLEMS[key]
    if nk is None:
        model, steps = load(str(ROOT / "tasks" / "tiger.yaml")), args.tiger_steps
    else:
        model = load(str(ROOT / "tasks" / "rock_sample.yaml"), n=nk[0], k=nk[1])
        steps = args.steps
    if args.clock == "cpu":      # the controller's clock argument, for every controller
        online.OnlineController.__init__.__defaults__ = (0, time.process_time)
    cpu, wall = [], []
    search = online.OnlinePlanner.search

    def timed(self, *a, **kw):
        w, c = time.perf_counter(), time.process_time()
        result = search(self, *a, **kw)
        wall.append(time.perf_counter() - w)
        cpu.append(time.process_time() - c)
        return result
    settings = OnlineSettings(time_per_step=args.time_per_step, seed=args.seed)
    simulate_online(model, OnlineSettings(trials_per_step=10), 1, args.seed)   # compile
    online.OnlinePlanner.search = timed
    try:
        start = time.perf_counter()
        out = simulate_online(model, settings, episodes_of(key, args), args.seed,
                              max_steps=steps)
        run_s = time.perf_counter() - start
    finally:
        online.OnlinePlanner.search = search
    s = out.stats
    return {"solver": "ipu online", "settings":
            f"defaults: {settings.particles:,} particles, {settings.rollout} rollouts, "
            f"c from the returns' spread, {out.mean_trials_per_step:,.0f} simulations a step",
            "mean": s.mean_discounted_reward, "half": s.ci95_discounted_reward,
            "episodes": s.episodes, "actions": s.mean_actions, "run_s": run_s,
            "fallbacks": out.fallbacks, **timing(cpu, wall)}


# ---------------------------------------------------------------- pomdp_py


def pomcp_clock(kind: str) -> None:
    """pomdp_py's planning_time is read from the time module its PO-UCT imports."""
    from pomdp_py.algorithms import po_uct
    po_uct.time = types.SimpleNamespace(time=time.process_time) if kind == "cpu" else time


def pomcp_row(key: str, args) -> dict:
    import pomdp_py
    pomcp_clock(args.clock)
    name, nk = PROBLEMS[key]
    if nk is None:
        make, depth, c, steps, init = make_tiger(args.particles), 3, 50.0, args.tiger_steps, 0
    else:
        make, depth, c, steps, init = make_rock_sample(*nk, args.particles), 30, 5.0, \
            args.steps, 1
    returns, actions, cpu, wall, sims, deprived = [], [], [], [], [], 0
    start_run = time.perf_counter()
    for e in range(episodes_of(key, args)):
        random.seed(args.seed * 100_003 + e)           # pomdp_py draws from `random`
        problem, finished, refill = make(random.Random(args.seed * 7_919 + e))
        planner = pomdp_py.POMCP(max_depth=depth, discount_factor=GAMMA,
                                 planning_time=args.time_per_step, num_sims=-1,
                                 exploration_const=c, num_visits_init=init,
                                 rollout_policy=problem.agent.policy_model)
        total, weight, t = 0.0, 1.0, 0
        for t in range(1, steps + 1):
            w, cp = time.perf_counter(), time.process_time()
            action = planner.plan(problem.agent)
            wall.append(time.perf_counter() - w)
            cpu.append(time.process_time() - cp)
            sims.append(planner.last_num_sims)
            reward = problem.env.state_transition(action, execute=True)
            observation = problem.env.provide_observation(problem.agent.observation_model,
                                                          action)
            total += weight * reward
            weight *= GAMMA
            if finished(problem):
                break
            problem.agent.update_history(action, observation)
            previous = problem.agent.belief
            try:
                planner.update(problem.agent, action, observation)
            except Exception:                  # particle deprivation: no particle of the
                deprived += 1                  # tree's node fits what was observed
                problem.agent.tree = None
                problem.agent.set_belief(refill(previous, action, observation))
        returns.append(total)
        actions.append(t)
    mean, half = interval(returns)
    return {"solver": "pomdp_py POMCP", "settings":
            f"{args.particles:,} particles, depth {depth}, c = {c:g}, random rollouts, "
            f"{statistics.fmean(sims):,.0f} simulations a step"
            + (f"; {deprived} refills" if deprived else ""),
            "mean": mean, "half": half, "episodes": len(returns),
            "actions": statistics.fmean(actions), "run_s": time.perf_counter() - start_run,
            **timing(cpu, wall)}


def rejection_refill(agent_models, particles: int, fresh):
    """A belief of ``particles`` states after (action, observation), by rejection from the
    previous belief through the agent's own models (when POMCP's node has none). When
    no state of the previous belief fits (the true state was lost from it), the states
    are drawn from ``fresh(state)``: the prior's hidden part, what is observable kept."""
    import pomdp_py
    transition, observation_model = agent_models

    def refill(previous, action, observation):
        states = list(previous.particles) if hasattr(previous, "particles") else \
            [previous.random() for _ in range(particles)]
        for draw in (lambda: random.choice(states), lambda: fresh(random.choice(states))):
            kept = []
            for _ in range(100 * particles):
                s = transition.sample(draw(), action)
                if observation_model.sample(s, action) == observation:
                    kept.append(s)
                    if len(kept) == particles:
                        return pomdp_py.Particles(kept)
            if kept:
                return pomdp_py.Particles(kept)
        raise RuntimeError("no state fits the observation")
    return refill


def make_tiger(particles):
    import pomdp_py
    from pomdp_py.problems.tiger.tiger_problem import TigerProblem, TigerState

    def make(rng):
        state = TigerState(rng.choice(["tiger-left", "tiger-right"]))
        histogram = pomdp_py.Histogram({TigerState("tiger-left"): 0.5,
                                        TigerState("tiger-right"): 0.5})
        problem = TigerProblem(0.15, state, histogram)
        problem.agent.set_belief(pomdp_py.Particles.from_histogram(histogram, particles),
                                 prior=True)
        refill = rejection_refill((problem.agent.transition_model,
                                   problem.agent.observation_model), particles,
                                  lambda s: TigerState(random.choice(["tiger-left",
                                                                      "tiger-right"])))
        return problem, lambda p: False, refill
    return make


def make_rock_sample(n, k, particles):
    import pomdp_py
    from pomdp_py.problems.rocksample import rocksample_problem as rs
    from pomdp_py.problems.rocksample.rocksample_problem import (
        RockSampleProblem, RockType, SampleAction, State)
    original = getattr(rs, "_ORIGINAL_REWARD", rs.RSRewardModel)
    rs._ORIGINAL_REWARD = original

    class Reward(original):
        """pomdp_py's RockSample reward with -100 for a sample where there is no rock."""

        def sample(self, state, action, next_state, normalized=False, **kwargs):
            if not state.terminal and isinstance(action, SampleAction) \
                    and state.position not in self._rock_locs:
                return -100
            return super().sample(state, action, next_state, normalized, **kwargs)

    rs.RSRewardModel = Reward        # what RockSampleProblem builds its agent and world on
    start, cells = layout(n, k)
    rocks = {pos: i for i, pos in enumerate(cells)}

    def make(rng):
        truth = tuple(RockType.GOOD if rng.random() < 0.5 else RockType.BAD for _ in rocks)
        belief = pomdp_py.Particles([State(start, tuple(
            RockType.GOOD if rng.random() < 0.5 else RockType.BAD for _ in rocks), False)
            for _ in range(particles)])
        problem = RockSampleProblem(n, k, State(start, truth, False), rocks, belief,
                                    half_efficiency_dist=20)
        assert isinstance(problem.agent.reward_model, Reward)
        assert isinstance(problem.env.reward_model, Reward)
        refill = rejection_refill((problem.agent.transition_model,
                                   problem.agent.observation_model), particles,
                                  lambda s: State(s.position, tuple(
                                      RockType.random() for _ in rocks), s.terminal))
        return problem, lambda p: p.env.state.terminal, refill
    return make


# ---------------------------------------------------------------- DESPOT


def build_despot(src: Path, cache: Path) -> Path:
    """DESPOT's rock_sample example, built from ``src`` with cmake into a folder of the
    cache named by a hash of the source's files; built once."""
    digest = hashlib.sha1()
    for path in sorted(p for p in src.rglob("*") if p.is_file() and ".git" not in p.parts):
        digest.update(str(path.relative_to(src)).encode())
        digest.update(path.read_bytes())
    build = cache / f"despot-{digest.hexdigest()[:12]}"
    binary = build / "examples" / "cpp_models" / "rock_sample" / "despot_rock_sample"
    if binary.exists():
        return binary
    build.mkdir(parents=True, exist_ok=True)
    print(f"building DESPOT from {src} into {build} ...", file=sys.stderr, flush=True)
    start = time.perf_counter()
    with open(build / "build.log", "w") as log:
        for cmd in (["cmake", "-S", str(src), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                     "-DDESPOT_BUILD_POMDPX=OFF"],
                    ["cmake", "--build", str(build), "--target", "despot_rock_sample",
                     "-j", str(os.cpu_count() or 1)]):
            if subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode:
                sys.exit(f"building DESPOT failed: see {build / 'build.log'}")
    print(f"built in {time.perf_counter() - start:.0f} s", file=sys.stderr, flush=True)
    return binary


def despot_map(n: int, k: int, path: Path) -> Path:
    """The layout as DESPOT's rock_sample reads a map file: a header of two words and the
    size twice, then the rows from the top (y = n - 1) down, R the start, - a rock."""
    start, cells = layout(n, k)
    rows = []
    for y in range(n - 1, -1, -1):
        rows.append(" ".join("R" if (x, y) == start else "-" if (x, y) in cells else "."
                             for x in range(n)))
    path.write_text(f"map_size = {n} {n}\n" + "\n".join(rows) + "\n")
    return path


def despot_row(key: str, args) -> dict:
    name, (n, k) = PROBLEMS[key]
    binary = build_despot(Path(args.despot_src).resolve(), Path(args.cache).expanduser())
    work = binary.parent
    mapfile = despot_map(n, k, work / f"map_{n}_{k}.txt")
    episodes = episodes_of(key, args)
    cmd = [str(binary), "-m", str(mapfile), "-t", str(args.time_per_step),
           "--runs", str(episodes), "-r", str(args.seed), "-s", str(args.steps), "-v", "3"]
    log_path = work / f"run_{n}_{k}.log"
    start = time.perf_counter()
    with open(log_path, "w") as log:
        code = subprocess.run(cmd, stdout=log, stderr=subprocess.STDOUT).returncode
    run_s = time.perf_counter() - start
    text = log_path.read_text()
    if code:
        sys.exit(f"DESPOT failed ({code}): see {log_path}")
    returns = [float(v) for v in re.findall(r"Total discounted reward = (\S+)", text)]
    steps = [int(v) for v in re.findall(r"Simulation terminated in (\d+) steps", text)]
    wall = [float(v) for v in re.findall(r"Time spent in \S*DESPOT\S*::Search\(\): (\S+)", text)]
    cpu = [float(v) for v in re.findall(
        r"Time \(CPU s\): path / expansion / backup / total = \S+ / \S+ / \S+ / (\S+)", text)]
    trials = [int(v) for v in re.findall(r"Trials: no\. / max length = (\d+) /", text)]
    assert len(returns) == episodes == len(steps), (len(returns), episodes, len(steps))
    mean, half = interval(returns)
    return {"solver": "DESPOT (C++ release)", "settings":
            f"defaults: 500 scenarios, depth 90, no regularisation, MDP / east bounds, "
            f"{statistics.fmean(trials):,.0f} trials a step",
            "mean": mean, "half": half, "episodes": len(returns),
            "actions": statistics.fmean(steps), "run_s": run_s, **timing(cpu, wall)}


# ---------------------------------------------------------------- the table


def episodes_of(key: str, args) -> int:
    if args.row_episodes:
        return args.row_episodes
    return args.tiger_episodes if key == "tiger" and args.tiger_episodes else args.episodes


HEADER = ("| problem | solver | settings | value ± 95% | search s a step, CPU mean / max | "
          "wall mean | actions | episodes |\n|---|---|---|---:|---:|---:|---:|---:|")


def line(r: dict) -> str:
    return (f"| {r['problem']} | {r['solver']} | {r['settings']} | {r['mean']:.2f} ± "
            f"{r['half']:.2f} | {r['cpu_mean']:.3f} / {r['cpu_max']:.3f} | "
            f"{r['wall_mean']:.3f} | {r['actions']:.1f} | {r['episodes']} |")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--only", nargs="*", default=DEFAULT_ROWS,
                    help="rows as solver:problem[=episodes], solver in ipu pomcp despot, "
                         "problem in " + " ".join(PROBLEMS))
    ap.add_argument("--episodes", type=int, default=200)
    ap.add_argument("--tiger-episodes", type=int, default=None)
    ap.add_argument("--time-per-step", type=float, default=1.0)
    ap.add_argument("--steps", type=int, default=90, help="most actions of a RockSample "
                    "episode (DESPOT's default)")
    ap.add_argument("--tiger-steps", type=int, default=60)
    ap.add_argument("--particles", type=int, default=1000, help="pomdp_py's particles")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--clock", choices=("cpu", "wall"), default="cpu")
    ap.add_argument("--despot-src", default=None)
    ap.add_argument("--cache", default="~/.cache/ipu-bench")
    ap.add_argument("--jsonl", default=None, help="append each row here as it is measured")
    ap.add_argument("--table", default=None, help="print the table of a --jsonl file, run "
                    "nothing")
    args = ap.parse_args()
    if args.table:
        rows = [json.loads(x) for x in Path(args.table).read_text().splitlines() if x]
        print(HEADER)
        for r in sorted(rows, key=order):
            print(line(r))
        return
    runners = {"ipu": ipu_row, "pomcp": pomcp_row, "despot": despot_row}
    rows = []
    for item in args.only:
        item, _, count = item.partition("=")
        args.row_episodes = int(count) if count else None
        solver, _, key = item.partition(":")
        if solver not in runners or key not in PROBLEMS:
            ap.error(f"unknown row {item!r}")
        if solver == "despot" and not args.despot_src:
            print(f"{item}: left out (no --despot-src)", file=sys.stderr)
            continue
        with contextlib.redirect_stdout(io.StringIO()):     # pomdp_py's own messages
            measured = runners[solver](key, args)
        r = {"problem": PROBLEMS[key][0], **measured,
             "time_per_step": args.time_per_step, "clock": args.clock, "seed": args.seed}
        rows.append(r)
        print(line(r), file=sys.stderr, flush=True)
        if args.jsonl:
            with open(args.jsonl, "a") as out:
                out.write(json.dumps(r) + "\n")
    print(f"\n{args.time_per_step:g} s of search a step ({args.clock} clock), seed "
          f"{args.seed}, RockSample episodes of at most {args.steps} actions, Tiger "
          f"{args.tiger_steps}\n")
    print(HEADER)
    for r in sorted(rows, key=order):
        print(line(r))


def order(r: dict) -> tuple[int, int]:
    problems = [name for name, _ in PROBLEMS.values()]
    solvers = ["ipu online", "pomdp_py POMCP", "DESPOT (C++ release)"]
    return problems.index(r["problem"]), solvers.index(r["solver"])


if __name__ == "__main__":
    main()
