"""`ipu agreement`: how often the task's model predicts what its pymunk world does."""

from __future__ import annotations

import sys
from pathlib import Path

from .commands import add_task_options, compile_checked, count, load_checked, seed
from .messages import EXIT_OK, bad_input, print_json


def add_agreement(sub) -> None:
    p = sub.add_parser(
        "agreement", help="compare the task's model with its pymunk world",
        description="Draw random reachable states (random legal walks in the model from "
        "true initial states), take every legal action of the chosen schemas once in the "
        "model and once in a pymunk world built from the same state, and report how often "
        "the observation and the observable next state agree.",
        epilog="example: ipu agreement tasks/box_stacking.yaml -p boxes=5 --states 400 "
        "--actions place --pictures out/")
    add_task_options(p)
    p.add_argument("--states", type=count(1, 1_000_000), default=200, metavar="N",
                   help="random states to draw (default 200)")
    p.add_argument("--walk", type=count(0, 10_000), default=8, metavar="K",
                   help="longest random walk that reaches a state (default 8)")
    p.add_argument("--actions", default="", metavar="SCHEMA,...",
                   help="only these action schemas (default: every one but questions)")
    p.add_argument("--seed", type=seed, default=0, metavar="S")
    p.add_argument("--pictures", metavar="DIR",
                   help="draw the worst disagreements (before and after) as PNG files here")
    p.add_argument("--worst", type=count(0, 1_000), default=6, metavar="K",
                   help="how many disagreements to draw (default 6)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_agreement)


def run_agreement(args) -> int:
    from ipu.hardware import ArmError
    from ipu.runtime.agreement import distinct, measure, random_states

    from ipu.app.pymunk_world import arm_factory
    _, task = load_checked(args)
    if task.world is None:
        return bad_input(f"{args.task}: task {task.name} has no world: section",
                         "add one (docs/language.md, 'The physical world')")
    schemas = {s.strip() for s in args.actions.split(",") if s.strip()} or None
    unknown = sorted((schemas or set()) - set(task.actions))
    if unknown:
        return bad_input(f"--actions: no action schema named {', '.join(unknown)}",
                         "schemas: " + ", ".join(task.actions))
    if args.states < 1 or args.walk < 0:
        return bad_input("--states must be at least 1 and --walk at least 0", None)
    if args.pictures and not Path(args.pictures).is_dir():
        return bad_input(f"--pictures {args.pictures}: not a folder", "create it first")
    model = compile_checked(args, task)
    states = distinct(model, random_states(model, args.states, args.seed, args.walk, schemas))
    result = measure(model, arm_factory(task.world), states, args.seed, schemas, (ArmError,))
    summary = _summary(model, result, args)
    if args.pictures:
        summary["pictures"] = _draw_worst(model, result, args)
    if args.json:
        print_json(summary)
    else:
        _print(summary)
    return EXIT_OK


def _summary(model, result, args) -> dict:
    confusion = [{"model": m, "world": w, "count": n}
                 for (m, w), n in sorted(result.confusion(model).items())]
    same_obs = sum(c.world_obs == c.model_obs for c in result.cases)
    n = len(result.cases)
    return {"task": model.task.name, "draws": args.states, "states": result.states, "cases": n,
            "agree": sum(c.agrees for c in result.cases), "share": round(result.share, 6),
            "same_observation": same_obs,
            "stopped": sum(c.stopped is not None for c in result.cases),
            "confusion": confusion}


def _print(summary) -> None:
    print(f"{summary['task']}: {summary['cases']} actions in {summary['states']} distinct states "
          f"({summary['draws']} drawn); "
          f"model and world agree in {summary['agree']} ({100 * summary['share']:.1f}%), "
          f"same observation in {summary['same_observation']}, world stopped in "
          f"{summary['stopped']}")
    print(f"  {'model says':<24} {'world does':<24} count")
    for row in summary["confusion"]:
        print(f"  {row['model']:<24} {row['world']:<24} {row['count']}")
    for path in summary.get("pictures", []):
        print(f"  drawn: {path}")


def _draw_worst(model, result, args) -> list[str]:
    from ipu.hardware import save
    from ipu.runtime.execute import WorldStop
    from ipu.runtime.physical import PhysicalWorld

    from ipu.app.pymunk_world import Frames, arm_factory
    out = []
    for i, case in enumerate(result.worst(args.worst)):
        world = PhysicalWorld(model, case.state, args.seed, arm_factory(model.task.world))
        frames = Frames(world)
        name = model.describe_action(case.action)
        try:
            obs = model.describe_obs(world.step(case.action)[0])
        except WorldStop as exc:              # draw where it stopped
            obs = f"stopped ({exc})"
        frames.add(f"{name}: model {model.describe_obs(case.model_obs)}, world {obs}")
        path = Path(args.pictures) / f"disagreement_{i + 1}.png"
        save(frames.images, path)
        out.append(str(path))
    print(f"drew {len(out)} disagreements in {args.pictures}", file=sys.stderr)
    return out
