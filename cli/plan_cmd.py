"""`ipu plan`, `ipu simulate`, `ipu graph`: plan a policy, evaluate it, draw it."""

from __future__ import annotations

import json
import time
from pathlib import Path

from ipu.runtime.policy_file import SOLVERS

from .commands import (add_task_options, compile_checked, count, load_checked, seconds,
                       seed, unwritable)
from .progress import hsvi_progress, planning_progress
from .report import EXIT_OK, bad_input, print_warnings

# Baselines and what they do: no plan, a rule applied at every step.
BASELINES = {"random": "a uniformly random useful action at every step, as in the thesis",
             "greedy": "the action of best expected immediate reward for the tracked belief"}


class BadPlanInput(Exception):
    """(message, hint) for a request the planner cannot serve."""


# --solver auto tries the exact search up to this many beliefs before it plans with PGI
# instead: box stacking's 10 boxes need 2,662,123 (about 10 minutes on a 2-core machine,
# where PGI's plan is 28% worse); each box has multiplied the beliefs by 4 to 5.
AUTO_EXACT_BELIEFS = 3_000_000
# --solver auto plans a stochastic task with HSVI when `ipu check` bounds its state space
# by this many states: 10^4.7 when the reference interpreter must enumerate them (about a
# millisecond a state), 10^6 when the compiled kernels can, as they can when the effects
# draw no random numbers (RockSample(11,11): 10^5.7, 270,336 flat states in 4 s)
AUTO_HSVI_LOG10_STATES = 4.7
AUTO_HSVI_COMPILED_LOG10_STATES = 6.0


# ---------------------------------------------------------------- plan


def add_plan(sub) -> None:
    p = sub.add_parser("plan", help="plan a policy graph and write a policy file",
                       description="Plan offline with policy graph improvement (pgi), its "
                       "constrained variant (cpgi), the exact solver for small tasks (exact: "
                       "deterministic ones, or stochastic ones with a horizon), heuristic "
                       "search value iteration over the flat model with both bounds (hsvi: "
                       "stochastic tasks of up to 1,000,000 states, 100,000 when their "
                       "effects draw random numbers), or a baseline: the "
                       "thesis' random useful-action policy (random) or greedy one-step "
                       "with belief tracking (greedy); auto: the exact optimum when the "
                       "task is deterministic and small enough, hsvi when it is stochastic "
                       "and small enough, else pgi (cpgi with constraints), the reason "
                       "printed.",
                       epilog="example: ipu plan tasks/box_stacking.yaml -p boxes=6 -o p.json")
    add_task_options(p)
    p.add_argument("--solver", choices=SOLVERS + ("auto",), default="pgi")
    p.add_argument("--length", type=count(1, 1_000), default=15, metavar="N",
                   help="policy length N: layers of the graph (default 15)")
    p.add_argument("--width", type=count(1, 1_000), default=15, metavar="M",
                   help="policy width M: nodes per layer (default 15)")
    p.add_argument("--particles", type=count(1, 1_000_000), default=1000, metavar="B",
                   help="belief particles B; a deterministic task whose prior has at most "
                   "B states plans on all of them exactly (default 1000)")
    p.add_argument("--iterations", type=count(1, 100_000), default=30, metavar="I",
                   help="most improvement iterations; planning stops earlier when the "
                   "value stops rising (default 30)")
    p.add_argument("--time-limit", type=seconds(0, 31_536_000), default=None,
                   metavar="S",
                   help="pgi/cpgi: start no iteration after S seconds and keep the best "
                   "graph so far; hsvi: start no trial after S seconds (default 120) "
                   "(the plan then depends on the machine's speed)")
    p.add_argument("--trials", type=count(1, 100_000_000), default=None, metavar="N",
                   help="hsvi: at most N trials, and no time limit unless --time-limit "
                   "is given (the same N gives the same policy on any machine)")
    p.add_argument("--seed", type=seed, default=0, metavar="S",
                   help="random seed: the same task, settings and seed give the same "
                   "policy (default 0)")
    p.add_argument("--objective", choices=("constraint", "thesis"), default="constraint",
                   help="cpgi: constraint first with reward to break ties, one objective "
                   "per iteration (default), or the thesis' alternating rule")
    p.add_argument("--periodic", choices=("auto", "yes", "no"), default="auto",
                   help="a periodic (infinite-horizon) graph; auto: when the task has "
                   "neither goal nor horizon")
    p.add_argument("--evaluation", choices=("auto", "rollout", "exact"), default="auto",
                   help="node values by particle rollouts, or exactly over the task's "
                   "flat model (small stochastic tasks); auto: exact for a stochastic "
                   "task with at most 2,000 states planned for reward")
    p.add_argument("--threads", type=count(1, 1_024), default=None, metavar="T",
                   help="threads for the rollouts of stochastic tasks (default: all "
                   "cores); results do not depend on it")
    p.add_argument("--knowledge", metavar="FILE",
                   help="start from what earlier trials learnt (written by ipu run "
                   "--knowledge FILE); a missing file is no knowledge yet")
    p.add_argument("-o", "--output", metavar="POLICY", default="policy.json")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(run=run_plan)


def _settings(args):
    from ipu.runtime.pgi import PGISettings
    periodic = {"auto": None, "yes": True, "no": False}[args.periodic]
    # the exact solver plans for reward, and so does PGI when it replans or stands in
    objective = args.objective if args.solver == "cpgi" else "reward"
    return PGISettings(length=args.length, width=args.width, particles=args.particles,
                       iterations=args.iterations, seed=args.seed, periodic=periodic,
                       objective=objective, evaluation=args.evaluation,
                       time_limit=args.time_limit)


def run_plan(args) -> int:
    from ipu.runtime.evaluation import interval_text
    from ipu.runtime.pgi import SettingsError
    from ipu.runtime.knowledge import apply_knowledge, read_knowledge
    if problem := unwritable("-o", args.output):
        return bad_input(*problem)
    spec, task = load_checked(args)
    print_warnings(task.warnings)
    model = compile_checked(args, task)
    knowledge = read_knowledge(args.knowledge, model) if args.knowledge else ({}, 0)
    model = apply_knowledge(model, knowledge[0])
    args.solver_reason = None
    if args.solver == "auto":
        args.solver, args.solver_reason = auto_solver(model)
    try:
        settings = _settings(args)
        settings.validate()
    except SettingsError as exc:
        return bad_input(str(exc), exc.hint or "see ipu plan --help")
    if args.threads:
        import numba
        numba.set_num_threads(max(1, min(args.threads, numba.config.NUMBA_NUM_THREADS)))
    start = time.perf_counter()
    try:
        with (hsvi_progress(args) if args.solver == "hsvi" else
              planning_progress(args, settings.iterations)) as progress:
            graph, value, cvalue, iterations, converged, notes, honest = solve(
                args, model, settings, progress)
    except BadPlanInput as exc:
        return bad_input(*exc.args)
    except SettingsError as exc:
        return bad_input(str(exc), exc.hint or "see ipu plan --help")
    plan_s = time.perf_counter() - start
    if args.solver_reason:
        notes.insert(0, f"solver auto chose {args.solver}: {args.solver_reason}")
    doc = plan_document(args, model, task, settings, graph, value, cvalue, iterations,
                    converged, notes, knowledge)
    if honest is not None:
        doc["value_estimate"] = honest.as_dict()
    from ipu.runtime.policy_file import write_policy
    write_policy(args.output, doc)
    summary = {"solver": args.solver, "solver_reason": args.solver_reason,
               "value": value, "iterations": iterations,
               "converged": converged, "plan_s": round(plan_s, 3),
               "compile_s": round(model.compile_s, 3), "policy": args.output,
               "constraint_value": cvalue, "notes": notes,
               "value_stderr": honest.stderr if honest else None,
               "value_method": honest.method if honest else
               ("exact" if args.solver == "exact" else None),
               "fitted_value": honest.fitted if honest else None,
               "constraint_rate": honest.constraint_rate if honest else None}
    if args.json:
        print(json.dumps(summary, indent=2))
    elif args.solver in BASELINES:
        print(f"{args.output}: the {args.solver} baseline ({BASELINES[args.solver]}); it has "
              "no graph and no planned value: ipu simulate runs it")
    else:
        shown = interval_text(honest) if honest else f"{value:.4f}"
        steps = "trials" if args.solver == "hsvi" else "iterations"
        print(f"{args.output}: {args.solver} policy, value {shown} after {iterations} "
              f"{steps} ({'converged' if converged else 'not converged'}), planned in "
              f"{plan_s:.2f} s (compile {model.compile_s:.2f} s)")
        if honest and args.solver == "cpgi":
            where = (f"of the {honest.episodes:,} fresh episodes" if honest.episodes
                     else "of trials (exactly)")
            print(f"  constraints kept in {100 * honest.constraint_rate:.1f}% {where}")
        if honest and honest.method != "exact":
            print(f"  diagnostic: the search measured {honest.fitted:.4f} on the particles "
                  "and random numbers it fitted")
        for note in notes:
            print(f"  note: {note}")
    return EXIT_OK


def solve(args, model, settings, progress=None):
    """(graph, value, constraint value, iterations, converged, notes, honest estimate)
    of ``args.solver`` on ``model``; ``progress`` as runtime.pgi.plan_pgi takes it."""
    from ipu.runtime.exact import ExactRefused, exact_graph, solve_exact
    from ipu.runtime.evaluation import plan_value
    from ipu.runtime.pgi import plan_pgi
    if args.solver == "exact":
        auto = bool(getattr(args, "solver_reason", None))
        try:
            result = solve_exact(model, AUTO_EXACT_BELIEFS if auto else None)
            graph = exact_graph(result, model)
        except ExactRefused as exc:
            if not auto:
                raise BadPlanInput(str(exc), exc.hint) from None
            args.solver, args.solver_reason = "pgi", f"the exact search stopped: {exc}"
            return solve(args, model, settings, progress)
        notes = [f"the exact optimum over {result.beliefs:,} beliefs"]
        if model.task.constraints:
            notes.append(_ignored_constraints(model, "the exact solver"))
        return graph, result.value, None, 1, True, notes, None
    if args.solver == "hsvi":
        return _solve_hsvi(args, model, settings, progress)
    if args.solver in BASELINES:
        from ipu.runtime.graph import PolicyGraph
        import numpy as np
        empty = PolicyGraph(np.zeros((1, 1), np.int32), np.zeros((1, 1, model.n_obs), np.int32),
                            np.zeros((1, 1)), np.zeros((1, 1)))
        return empty, float("nan"), None, 0, True, [f"the {args.solver} baseline has no "
                                                    "graph; ipu simulate runs it"], None
    result = plan_pgi(model, settings, progress)
    notes = []
    if args.solver == "pgi" and model.task.constraints:
        notes.append(_ignored_constraints(model, "pgi"))
    if result.fell_back:
        notes.append("no policy found that meets every constraint; planned by reward "
                     "instead (the thesis' fallback)")
    if result.evaluation == "exact":
        notes.append("node values computed exactly over the task's flat model")
    if result.timed_out:
        notes.append(f"stopped at the time limit ({settings.time_limit:g} s) after "
                     f"{result.iterations} iterations with the best graph so far")
    honest = plan_value(model, result, settings)
    cvalue = result.constraint_value if args.solver == "cpgi" else None
    return (result.graph, honest.value, cvalue, result.iterations, result.converged, notes,
            honest)


def _solve_hsvi(args, model, settings, progress):
    from ipu.compiler.errors import CheckError
    from ipu.runtime.hsvi import DEFAULT_TIME_LIMIT, MEMORY_BUDGET, gap_text, plan_hsvi
    auto = bool(getattr(args, "solver_reason", None))
    if not 0 < model.discount < 1:
        raise BadPlanInput(f"hsvi needs a discount below 1, not {model.discount:g}",
                           "plan with --solver pgi")

    trials = getattr(args, "trials", None)
    limit = settings.time_limit
    if limit is None:
        limit = float("inf") if trials else DEFAULT_TIME_LIMIT
    try:
        graph, result = plan_hsvi(model, limit, settings.seed, settings.particles, progress,
                                  max_trials=trials or 100_000_000)
    except CheckError as exc:
        if not auto:
            raise BadPlanInput(f"hsvi needs the flat model: {exc.message}",
                               "plan with --solver pgi") from None
        args.solver, args.solver_reason = "pgi", f"the flat model is too big: {exc.message}"
        return solve(args, model, settings)          # (the progress shown is hsvi's)
    notes = [f"HSVI bounds after {result.trials:,} trials: "
             f"{gap_text(result)}; the policy is worth the lower bound exactly "
             f"({graph.width:,} nodes)"]
    if result.timed_out:
        notes.append(f"stopped at the time limit ({limit:g} s) before the gap closed")
    elif result.out_of_memory:
        notes.append(f"stopped at the memory budget of the bounds "
                     f"({MEMORY_BUDGET / 2**30:g} GiB) before the gap closed")
    elif not result.converged:
        notes.append(f"stopped after the {trials:,} trials --trials allows, before the gap "
                     "closed")
    if model.task.constraints:
        notes.append(_ignored_constraints(model, "hsvi"))
    return graph, result.lower, None, result.trials, result.converged, notes, None


def auto_solver(model) -> tuple[str, str]:
    """(solver, why) for --solver auto: exact for a deterministic task without
    constraints (it falls back to pgi when the search passes AUTO_EXACT_BELIEFS), hsvi
    for a small stochastic one (pgi when its flat model is too big), else cpgi for a
    task with constraints and pgi for the rest."""
    if model.task.constraints:
        n = len(model.task.constraints)
        return "cpgi", (f"the task has {n} constraint{'s' * (n != 1)}, which only the "
                        "constrained planner keeps")
    from ipu.compiler.reference import effects_draw
    log10 = model.task.stats.get("state_space_log10", float("inf"))
    limit = (AUTO_HSVI_LOG10_STATES if effects_draw(model.task)
             else AUTO_HSVI_COMPILED_LOG10_STATES)
    if model.n_uniforms and 0 < model.discount < 1 and log10 <= limit:
        return "hsvi", (f"the task's steps draw random numbers and it has at most about "
                        f"10^{log10:.1f} states: point-based search over its flat model, "
                        "with the optimum's upper bound")
    if model.n_uniforms:
        return "pgi", ("the task's steps draw random numbers and it has about "
                       f"10^{log10:.1f} states, too many for the flat model")
    return "exact", (f"the task is deterministic given its hidden values: the optimum, "
                     f"when the search needs at most {AUTO_EXACT_BELIEFS:,} beliefs")


def _ignored_constraints(model, solver) -> str:
    n = len(model.task.constraints)
    return (f"the task has {n} constraint{'s' * (n != 1)} and {solver} plans for reward "
            "alone, so they were ignored; plan with --solver cpgi to keep them")


def plan_document(args, model, task, settings, graph, value, cvalue, iterations, converged,
                  notes, knowledge):
    """The policy file's document; reads ``args.task``, ``prefs``, ``solver``, ``seed``
    and ``knowledge`` (the path the knowledge came from)."""
    from dataclasses import asdict

    from ipu.runtime.beliefs import node_statistics
    from ipu.runtime.knowledge import knowledge_json
    from ipu.runtime.policy_file import policy_document
    stats = {}
    if args.solver not in BASELINES:
        stats = node_statistics(model, graph, model.sample_initial(settings.particles,
                                                                    settings.seed),
                                settings.seed)
    params = {name: _param_text(p, task) for name, p in task.params.items()}
    doc = policy_document(model, graph, task_path=args.task, params=params,
                          solver=args.solver, settings=asdict(settings) | {"prefs": args.prefs},
                          seed=args.seed, value=value, constraint_value=cvalue,
                          iterations=iterations, converged=converged, notes=notes,
                          beliefs=stats)
    if knowledge[0]:
        doc["knowledge"] = {"file": args.knowledge, "trials": knowledge[1],
                            "marginals": knowledge_json(model, knowledge[0])}
    return doc


def _param_text(p, task) -> str:
    if p.ty.kind == "enum":
        return task.enums[p.ty.name][p.value]
    if p.ty.kind == "bool":
        return "true" if p.value else "false"
    return repr(p.value) if isinstance(p.value, float) else str(p.value)


# ---------------------------------------------------------------- policy → model


def load_policy_model(path, task_override=None, prefs_override=None):
    """Read a policy file and rebuild its task's Model; refuse a hash mismatch. The task
    and preference files are found where the policy says, unless given again (moved)."""
    from argparse import Namespace

    from ipu.runtime.knowledge import apply_knowledge, knowledge_from_json
    from ipu.runtime.policy_file import (check_against_model, check_task_hash,
                                         graph_from_document, read_policy)
    doc = read_policy(path)
    settings = doc["solver"]["settings"]
    task_path = task_override or doc["task"]["path"]
    ns = Namespace(task=task_path, prefs=prefs_override or settings.get("prefs"),
                   max_actions=100_000,
                   params=[f"{k}={v}" for k, v in doc["task"]["params"].items()],
                   params_origin=f"<the parameters recorded in {path}>")
    _, task = load_checked(ns)
    model = compile_checked(ns, task)
    check_task_hash(doc, model, path)
    check_against_model(doc, model, path)
    if "knowledge" in doc:
        model = apply_knowledge(model, knowledge_from_json(model, doc["knowledge"]["marginals"]))
    return doc, graph_from_document(doc), model


# ---------------------------------------------------------------- simulate


def add_simulate(sub) -> None:
    p = sub.add_parser("simulate", help="run a policy many times in the model",
                       description="Run the policy from sampled hidden values; report success "
                       "rate, actions, discounted reward with a 95% interval, constraint "
                       "satisfaction and questions asked.",
                       epilog="example: ipu simulate p.json --episodes 1000 --json")
    p.add_argument("policy", metavar="POLICY")
    p.add_argument("--episodes", type=count(1, 10_000_000), default=1000, metavar="E")
    p.add_argument("--seed", type=seed, default=0, metavar="S")
    p.add_argument("--task", metavar="TASK", help="the task file, if it has moved")
    p.add_argument("--prefs", metavar="FILE", help="the preference file, if it has moved")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_simulate)


def run_simulate(args) -> int:
    from ipu.runtime.baselines import simulate_greedy, simulate_random
    from ipu.runtime.simulate import simulate_graph
    doc, graph, model = load_policy_model(args.policy, args.task, args.prefs)
    if doc["solver"]["name"] == "random":
        stats = simulate_random(model, args.episodes, args.seed,
                                max_steps=model.horizon or 100_000)
    elif doc["solver"]["name"] == "greedy":
        stats = simulate_greedy(model, args.episodes, args.seed,
                                particles=int(doc["solver"]["settings"]["particles"]))
    else:
        stats = simulate_graph(model, graph, args.episodes, args.seed)
    out = stats.as_dict()
    if args.json:
        print(json.dumps(out, indent=2))
        return EXIT_OK
    for key, value in out.items():
        print(f"  {key:<24} {value:.4f}" if isinstance(value, float) else f"  {key:<24} {value}")
    return EXIT_OK


# ---------------------------------------------------------------- graph


def add_graph(sub) -> None:
    p = sub.add_parser("graph", help="draw a policy graph (DOT, or SVG/PNG with Graphviz)",
                       description="Draw the policy graph: nodes show the action and what "
                       "the particles there believe about hidden properties; edges show "
                       "the observation and its probability.",
                       epilog="example: ipu graph p.json -o p.dot")
    p.add_argument("policy", metavar="POLICY")
    p.add_argument("-o", "--output", metavar="FILE", default="policy.dot",
                   help="FILE.dot, FILE.svg or FILE.png (the last two need Graphviz)")
    p.set_defaults(run=run_graph)


def run_graph(args) -> int:
    from ipu.runtime.policy_file import atomic_write_bytes, read_policy
    from ipu.runtime.render import NoGraphviz, render_image, to_dot
    if problem := unwritable("-o", args.output):
        return bad_input(*problem)
    doc = read_policy(args.policy)
    solver = doc["solver"]["name"]
    if solver in BASELINES:
        return bad_input(f"{args.policy}: the {solver} baseline has no graph to draw "
                         f"({BASELINES[solver]})", "plan with --solver pgi for a graph; "
                         "ipu simulate runs baselines")
    dot = to_dot(doc)
    suffix = Path(args.output).suffix.lower()
    if suffix not in (".dot", ".svg", ".png"):
        return bad_input(f"cannot write '{args.output}'", "use a .dot, .svg or .png file name")
    try:
        data = dot.encode() if suffix == ".dot" else render_image(dot, suffix[1:])
    except NoGraphviz as exc:
        beside = Path(args.output).with_suffix(".dot")
        atomic_write_bytes(beside, dot.encode())
        return bad_input(f"cannot write {args.output}: {exc}; the graph was written as "
                         f"{beside} instead", "install graphviz (apt-get install graphviz) "
                         f"or render it yourself: dot -T{suffix[1:]} {beside}")
    atomic_write_bytes(Path(args.output), data)
    print(f"{args.output}: {dot.count(' [label=') - dot.count(' -> ')} nodes drawn")
    return EXIT_OK
