"""ipu's planners beside pomdp_py's POMCP on Tiger and RockSample: one machine, one run,
the same number of episodes, the same step limit and discount.

    .venv/bin/pip install -e '.[bench]'          # pomdp-py, an optional extra
    .venv/bin/python bench/bench_peers.py [--only tiger rs44] [--episodes 100]
        [--steps 60] [--sims 1000] [--seed 0]

Both sides play the same model. Tiger: listening right with 0.85, +10 / -100, the
tiger placed again after a door opens, discount 0.95. RockSample(4,4): the standard
layout, a sensor with half-efficiency distance 20, and RockSample.jl's and pomdp_py's
convention that a move off the grid or a sample where there is no rock costs nothing
(ipu: `-p illegal_penalty=0 -p half_efficiency=20`). An episode ends when the rover leaves or after --steps
actions; its value is the discounted sum of its rewards.

ipu plans offline once (PGI with exact evaluation over the flat model, which both tasks
are small enough for) and runs the graph for every episode; POMCP (pomdp_py's, in
Cython) plans online before every action with --sims simulations from 1,000
particles, with the search depth and exploration constant of pomdp_py's own examples
(Tiger: depth 3, c = 50; deeper searches do worse there, their random rollouts opening
doors: depth 20 averaged -100 over 40 episodes; RockSample: depth 30, c = 5). Each row: mean discounted return over the episodes ± the 95% interval
(1.96 standard errors), and the time spent planning (ipu: the one offline plan; POMCP:
summed over every step of every episode) and per episode. Prints a markdown table.
"""

from __future__ import annotations

import argparse
import math
import random
import statistics
import time

from ipu.runtime.pgi import PGISettings, plan_pgi
from ipu.runtime.simulate import simulate_graph
from ipu.testing import load

GAMMA = 0.95
RS44_ROCKS = [(3, 1), (2, 1), (1, 3), (1, 0)]        # tasks/rock_sample.yaml's rs4_4


def interval(values) -> tuple[float, float]:
    mean = statistics.fmean(values)
    half = 1.96 * statistics.stdev(values) / math.sqrt(len(values)) if len(values) > 1 else 0
    return mean, half


# ---------------------------------------------------------------- ipu


def ipu_row(name, path, params, settings, args) -> dict:
    model = load(path, **params)
    plan_pgi(model, PGISettings(length=2, width=2, iterations=1))      # warm the passes
    start = time.perf_counter()
    plan = plan_pgi(model, settings)
    plan_s = time.perf_counter() - start
    start = time.perf_counter()
    stats = simulate_graph(model, plan.graph, args.episodes, args.seed, max_steps=args.steps)
    run_s = time.perf_counter() - start
    return {"problem": name, "solver": "ipu PGI (offline, exact evaluation)",
            "settings": f"N = {settings.length}, M = {settings.width}, "
                        f"{plan.iterations} iterations",
            "mean": stats.mean_discounted_reward, "half": stats.ci95_discounted_reward,
            "plan_s": plan_s, "episode_s": (plan_s + run_s) / args.episodes}


# ---------------------------------------------------------------- pomdp_py


def pomcp_episodes(make, args, depth, exploration) -> dict:
    """Run POMCP for args.episodes episodes; ``make(rng)`` builds (problem, terminal)."""
    import pomdp_py
    returns, plan_s = [], 0.0
    for e in range(args.episodes):
        random.seed(args.seed * 100_003 + e)           # pomdp_py draws from `random`
        problem, finished = make(random.Random(args.seed * 7_919 + e))
        planner = pomdp_py.POMCP(max_depth=depth, discount_factor=GAMMA,
                                 num_sims=args.sims, exploration_const=exploration,
                                 rollout_policy=problem.agent.policy_model)
        total, weight = 0.0, 1.0
        for _ in range(args.steps):
            start = time.perf_counter()
            action = planner.plan(problem.agent)
            plan_s += time.perf_counter() - start
            reward = problem.env.state_transition(action, execute=True)
            observation = problem.env.provide_observation(problem.agent.observation_model,
                                                          action)
            total += weight * reward
            weight *= GAMMA
            if finished(problem):
                break
            problem.agent.update_history(action, observation)
            start = time.perf_counter()
            planner.update(problem.agent, action, observation)
            plan_s += time.perf_counter() - start
        returns.append(total)
    mean, half = interval(returns)
    return {"mean": mean, "half": half, "plan_s": plan_s,
            "episode_s": plan_s / args.episodes}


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
        return problem, lambda p: False
    return make


def make_rock_sample(particles):
    import pomdp_py
    from pomdp_py.problems.rocksample.rocksample_problem import (RockSampleProblem, RockType,
                                                                 State)
    n = 4
    rocks = {pos: i for i, pos in enumerate(RS44_ROCKS)}
    start = (0, n // 2)

    def make(rng):
        truth = tuple(RockType.GOOD if rng.random() < 0.5 else RockType.BAD
                      for _ in rocks)
        belief = pomdp_py.Particles([State(start, tuple(
            RockType.GOOD if rng.random() < 0.5 else RockType.BAD for _ in rocks), False)
            for _ in range(particles)])
        problem = RockSampleProblem(n, len(rocks), State(start, truth, False), rocks, belief,
                                    half_efficiency_dist=20)
        return problem, lambda p: p.env.state.terminal
    return make


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--only", nargs="*", default=["tiger", "rs44"])
    ap.add_argument("--episodes", type=int, default=100)
    ap.add_argument("--steps", type=int, default=60)
    ap.add_argument("--sims", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    rows = []
    if "tiger" in args.only:
        rows.append(ipu_row("Tiger", "tasks/tiger.yaml", {},
                            PGISettings(length=15, width=15, iterations=100), args))
        rows.append({"problem": "Tiger", "solver": "pomdp_py POMCP (online)",
                     "settings": f"{args.sims} sims, depth 3, c = 50",
                     **pomcp_episodes(make_tiger(1000), args, 3, 50)})
    if "rs44" in args.only:
        rows.append(ipu_row("RockSample(4,4)", "tasks/rock_sample.yaml",
                            {"illegal_penalty": "0", "half_efficiency": "20"},
                            PGISettings(length=20, width=15, iterations=50), args))
        rows.append({"problem": "RockSample(4,4)", "solver": "pomdp_py POMCP (online)",
                     "settings": f"{args.sims} sims, depth 30, c = 5",
                     **pomcp_episodes(make_rock_sample(1000), args, 30, 5)})
    print(f"{args.episodes} episodes of at most {args.steps} steps each, seed {args.seed}\n")
    print("| problem | solver | settings | value (95% interval) | planning s | s per episode |")
    print("|---|---|---|---:|---:|---:|")
    for r in rows:
        print(f"| {r['problem']} | {r['solver']} | {r['settings']} | {r['mean']:.2f} ± "
              f"{r['half']:.2f} | {r['plan_s']:.1f} | {r['episode_s']:.3f} |")


if __name__ == "__main__":
    main()
