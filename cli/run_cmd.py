"""`ipu run`: execute a policy once against a world, asking a user the policy's questions,
tracking the belief, replanning when the graph cannot be followed; keep what was learnt."""

from __future__ import annotations

import json
import os
import select
import sys
import time
from pathlib import Path

from .plan_cmd import load_policy_model
from .commands import seconds, seed, unwritable
from .report import EXIT_OK, bad_input


def add_run(sub) -> None:
    p = sub.add_parser("run", help="execute a policy once, asking the user its questions",
                       description="Execute the policy against a world: follow the graph, "
                       "track the belief with particles, replan from the belief when the "
                       "graph cannot be followed, ask the user where the policy asks. The "
                       "world is the task's own model, or the pymunk physics world of its "
                       "world: section, where a simulated arm moves the bodies and the "
                       "state is read back from the settled poses.",
                       epilog="example: ipu run p.json --world pymunk --render run.gif "
                       "--hidden unknown_1.coin=1 --knowledge k.json --log run.jsonl")
    p.add_argument("policy", metavar="POLICY")
    p.add_argument("--world", default="model", metavar="model|pymunk|tcp://HOST:PORT",
                   help="model: the task's own model; pymunk: 2D physics with a simulated "
                   "arm, as the task's world: section binds it; tcp://HOST:PORT: a robot "
                   "bridge speaking the link protocol (docs/hardware.md; ipu bridge runs "
                   "a simulated one). Hidden values come from --hidden or are sampled "
                   "from the policy's initial belief")
    p.add_argument("--token", default=os.environ.get("IPU_BRIDGE_TOKEN"), metavar="T",
                   help="tcp world: the bridge's shared token (default: $IPU_BRIDGE_TOKEN)")
    p.add_argument("--command-timeout", type=seconds(0, 3600), default=30.0, metavar="S",
                   help="tcp world: seconds one attempt at an arm command may take before "
                   "it is sent again (default 30)")
    p.add_argument("--answer-timeout", type=seconds(0, 86_400), metavar="S",
                   help="terminal user: a question not answered within S seconds is "
                   "counted as asked and answered with nothing")
    p.add_argument("--render", metavar="FILE.gif|FILE.png",
                   help="pymunk world: draw the world after every step (an animated GIF, "
                   "or a PNG sheet of all frames)")
    p.add_argument("--user", default="truthful", metavar="truthful|terminal|noisy:P",
                   help="who answers questions: the world's truth (with the task's "
                   "reliability), a person at this terminal, or right with probability P")
    p.add_argument("--hidden", default="", metavar="K=V,...",
                   help="true values of hidden properties, e.g. unknown_1.coin=1")
    p.add_argument("--knowledge", metavar="FILE",
                   help="after the trial, store what was learnt about hidden static "
                   "properties here (read it with ipu plan --knowledge FILE)")
    p.add_argument("--log", metavar="FILE.jsonl", help="one JSON line per action")
    p.add_argument("--seed", type=seed, default=0, metavar="S")
    p.add_argument("--task", metavar="TASK", help="the task file, if it has moved")
    p.add_argument("--prefs", metavar="FILE", help="the preference file, if it has moved")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_run)


def run_run(args) -> int:
    from ipu.hardware import ArmError
    from ipu.runtime.knowledge import read_knowledge
    from ipu.runtime.pgi import PGISettings, SettingsError
    from ipu.runtime.documents import JsonLinesLog
    from ipu.runtime.execute import TerminalUser, execute
    from ipu.runtime.tracking import ImpossibleHistory
    doc, graph, model = load_policy_model(args.policy, args.task, args.prefs)
    if doc["solver"]["name"] in ("random", "greedy"):
        return bad_input(f"{args.policy}: the {doc['solver']['name']} baseline has no graph to "
                    "run", "ipu simulate runs baselines; plan with --solver pgi to run")
    try:
        user = _user(args.user, args.seed, args.answer_timeout)
        state = true_state(model, args.hidden, args.seed)
        problem = _unusable_outputs(args, model)
    except ValueError as exc:
        return bad_input(*exc.args)
    if problem:
        return bad_input(*problem)
    trials = read_knowledge(args.knowledge, model)[1] if args.knowledge else 0
    try:
        settings = _replan_settings(doc, PGISettings)
    except SettingsError as exc:
        return bad_input(f"{args.policy}: solver.settings: {exc}",
                         "plan again with `ipu plan TASK -o FILE`")
    try:
        world = make_world(args, model, state)
    except ArmError as exc:                      # the robot bridge is unreachable or refuses
        return bad_input(f"--world {args.world}: {exc}", "is the bridge running and is this "
                         "its address? `ipu bridge --port P` starts a simulated one")
    if isinstance(user, TerminalUser):
        user.state = world.observed
    frames = _frames(world) if args.render else None
    log = JsonLinesLog(Path(args.log)) if args.log else None
    show = _steps(None if args.json else _printer(model), frames,
                  log.write if log else None)
    try:
        trial = execute(model, graph, world, user, settings, args.seed, on_step=show,
                        replan_exact=doc["solver"]["name"] == "exact")
    except KeyboardInterrupt:
        return _interrupted(world, log)
    except ImpossibleHistory as exc:
        return bad_input(str(exc), "the answers contradict each other or the task's model")
    except NoAnswer as exc:
        return bad_input(*exc.args)
    except SettingsError as exc:                   # the policy's own settings are unusable
        return bad_input(f"replanning during the trial: {exc}", exc.hint)
    finally:
        if log:
            log.close()
        _close(world)
    _keep_knowledge(args, model, world, trial, trials)
    if frames is not None:
        frames.save(args.render)
    if trial.stopped:
        print(f"ipu run: the trial stopped safely: {trial.stopped}", file=sys.stderr)
    summary = trial_summary(model, trial, args)
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        for key, value in summary.items():
            if key == "totals":
                for channel, total in value.items():
                    print(f"  {channel + ' (total)':<20} {total}")
            elif value is not None and key != "fallen":
                print(f"  {key:<20} {value}")
    return EXIT_OK


def _keep_knowledge(args, model, world, trial, trials: int) -> None:
    """What the trial learnt, with how it went, when it ended or stopped."""
    from ipu.runtime.knowledge import (PHYSICAL_DOUBT, static_hidden_slots, with_doubt,
                                       write_knowledge)
    if not args.knowledge or (trial.status == 0 and not trial.stopped):
        return
    learnt = trial.belief.marginals(static_hidden_slots(model))
    if not world.follows_model:
        learnt = with_doubt(model, learnt, PHYSICAL_DOUBT)
    outcome = "stopped" if trial.stopped else "goal" if trial.success else "failed"
    write_knowledge(args.knowledge, model, learnt, trials + 1, {
        "world": args.world, "outcome": outcome, "actions": trial.actions,
        "questions": trial.questions, "unanswered": trial.unanswered,
        "surprises": trial.surprises, "stopped": trial.stopped})


def _interrupted(world, log) -> int:
    """Ctrl-C during a trial: the arm goes home, the log keeps the steps taken."""
    arm = getattr(world, "arm", None)
    said = ""
    if arm is not None:
        try:
            home = getattr(arm, "halt", None) or arm.home
            said = "; the arm was sent home" if home() is not False else \
                "; the arm did not confirm going home"
        except Exception as exc:                 # noqa: BLE001 - reported, never raised
            said = f"; the arm could not be sent home: {exc}"
        _close(world)
    if log:
        log.close()
        said += f"; {log.path} holds the {log.lines} steps taken"
    print(f"ipu run: interrupted{said}", file=sys.stderr)
    return 130


def _close(world) -> None:
    close = getattr(getattr(world, "arm", None), "close", None)
    if close:
        close()


def make_world(args, model, state):
    from ipu.runtime.execute import ModelWorld
    if args.world == "model":
        return ModelWorld(model, state, args.seed)
    from ipu.hardware import ArmError
    from ipu.runtime.physical import PhysicalWorld
    if args.world == "pymunk":
        from .pymunk_world import arm_factory
        make_arm = arm_factory(model.task.world)
    else:
        from ipu.hardware.tcp_arm import LinkSettings

        from .tcp_world import parse_address, tcp_arm_factory
        host, port = parse_address(args.world)
        link = LinkSettings(command_timeout=args.command_timeout, token=args.token)
        make_arm = tcp_arm_factory(model.task.world, host, port, link)
    return PhysicalWorld(model, state, args.seed, make_arm, (ArmError,))


def _frames(world):
    from .pymunk_world import Frames
    return Frames(world)


def _steps(*callbacks):
    """One on_step that calls each of the given ones (None skipped)."""
    live = [c.on_step if hasattr(c, "on_step") else c for c in callbacks if c is not None]

    def on_step(record):
        for c in live:
            c(record)
    return on_step


def _unusable_outputs(args, model):
    """(message, hint) when an option cannot work, found before the trial starts;
    ValueError (message, hint) for an address that is not one."""
    if args.world not in ("model", "pymunk"):
        from .tcp_world import parse_address
        parse_address(args.world)
    if args.world != "model" and model.task.world is None:
        return (f"{model.task.file}: task {model.task.name} has no world: section, so it "
                f"cannot run in a physical world ({args.world})", "add a world: section that binds its "
                "bodies and arm motions (docs/language.md, 'The physical world'), or run "
                "with --world model")
    if args.answer_timeout is not None and args.user != "terminal":
        return ("--answer-timeout is for a person at the terminal",
                "add --user terminal, or drop --answer-timeout")
    if args.render and args.world != "pymunk":
        return ("--render draws the pymunk world; the model world has no pictures",
                "add --world pymunk, or drop --render (ipu graph draws the policy)")
    if args.render and Path(args.render).suffix.lower() not in (".gif", ".png"):
        return (f"--render {args.render}: give a .gif or .png file", "e.g. --render run.gif")
    for option, path in (("--log", args.log), ("--knowledge", args.knowledge),
                         ("--render", args.render)):
        if problem := unwritable(option, path):
            return problem
    return None


def _user(text: str, seed: int, answer_timeout: float | None = None):
    from ipu.runtime.execute import NoisyUser, TerminalUser, TruthfulUser
    if text == "truthful":
        return TruthfulUser()
    if text == "terminal":
        return TerminalUser(ask=lambda prompt: _ask(prompt, answer_timeout),
                            say=lambda line: print(line, file=sys.stderr))
    if text.startswith("noisy:"):
        try:
            p = float(text[len("noisy:"):])
        except ValueError:
            p = -1.0
        if 0.0 <= p <= 1.0:
            return NoisyUser(p, seed)
    raise ValueError(f"--user {text}: expected truthful, terminal or noisy:P with P in 0..1",
                     "e.g. --user noisy:0.9")


class NoAnswer(Exception):
    """(message, hint): the person at the terminal gave no answer."""


def _ask(prompt: str, timeout: float | None) -> str:
    """One line typed on standard input, read from its file descriptor (so that nothing
    waits unseen in a buffer while the clock runs); AnswerTimeout when none came."""
    from ipu.runtime.users import AnswerTimeout
    sys.stderr.write(prompt)
    sys.stderr.flush()
    fd, line = sys.stdin.fileno(), b""
    deadline = None if timeout is None else time.monotonic() + timeout
    while not line.endswith(b"\n"):
        wait = None if deadline is None else max(deadline - time.monotonic(), 0.0)
        if not select.select([fd], [], [], wait)[0]:
            sys.stderr.write("\n")
            raise AnswerTimeout(timeout)
        chunk = os.read(fd, 1)
        if not chunk:
            if line:
                break
            raise NoAnswer("no answer: standard input ended", "answer on the terminal, or "
                           "use --user truthful")
        line += chunk
    return line.decode("utf-8", "replace")


def true_state(model, text: str, seed: int):
    """The world's initial state: sampled from the policy's belief, then --hidden."""
    state = model.sample_initial(1, seed + 104_729)[0].copy()
    names = {model.layout.names[s]: s for s in model.hidden_slots}
    for item in filter(None, (x.strip() for x in text.split(","))):
        name, sep, value = item.partition("=")
        if not sep or name.strip() not in names:
            raise ValueError(f"--hidden {item}: not NAME=VALUE with a hidden property NAME",
                             "hidden properties: " + ", ".join(names))
        slot = names[name.strip()]
        state[slot] = _hidden_value(model, slot, name.strip(), value.strip(), item)
    return state


def _hidden_value(model, slot: int, name: str, text: str, item: str) -> int:
    """The slot value of a --hidden item: an integer in the domain, an enum value's
    name, or true/false."""
    obj, prop = model.layout.slots[slot]
    decl = model.task.objects[obj]
    ty = model.task.types[decl.type_name].prop(prop).ty
    lo, hi = decl.domains[prop]
    words = {}
    if ty.kind == "enum":
        words = {v: i for i, v in enumerate(model.task.enums[ty.name])}
    elif ty.kind == "bool":
        words = {"false": 0, "true": 1}
    if text in words:
        return words[text]
    try:
        v = int(text)
    except ValueError:
        v = None
    if v is None or not lo <= v <= hi:
        takes = ", ".join(words) if words else f"{lo}..{hi}"
        raise ValueError(f"--hidden {item}: {name} takes {takes}",
                         f"e.g. --hidden {name}={next(iter(words), lo)}")
    return v


def _replan_settings(doc, settings_type):
    """The policy's own solver settings, for plans made during execution."""
    known = settings_type.__dataclass_fields__
    kept = {k: v for k, v in doc["solver"]["settings"].items() if k in known}
    settings = settings_type(**kept)
    settings.validate()              # SettingsError: the policy file's settings, refused
    return settings


def _printer(model):
    def show(step):
        mark = "  (replanned: " + step["replanned"] + ")" if step["replanned"] else ""
        print(f"{step['t']:3d}  {step['action']:<28} → {step['observation']}{mark}")
    return show


def trial_summary(model, trial, args) -> dict:
    from ipu.compiler.layout import STATUS_NAMES
    totals = observation_totals(model, trial.steps)
    status = "stopped" if trial.stopped else STATUS_NAMES[trial.status]
    return {"success": trial.success, "actions": trial.actions,
            "questions": trial.questions, "fallen": totals.get("fallen"),
            "discounted_reward": round(trial.discounted_reward, 9),
            "unanswered": trial.unanswered, "replans": trial.replans,
            "surprises": trial.surprises,
            "status": status, "stopped": trial.stopped, "world": args.world,
            "log": args.log, "knowledge": args.knowledge, "render": args.render,
            "totals": totals}


def observation_totals(model, steps) -> dict:
    """Per integer observation channel, the sum of its values over the trial (the
    contract's ``fallen`` is that sum for a channel called ``fallen``)."""
    index = {name: i for i, name in enumerate(model.obs_names)}
    totals: dict[str, int] = {}
    for step in steps:
        symbol = index.get(step["observation"])       # None: a question nobody answered
        if symbol is None:
            continue
        sig = model.alphabet.owner(symbol)
        for channel, i in zip(sig.channels, sig.decode(symbol)):
            if channel.ty.kind == "int" and i < len(channel.values):
                totals[channel.name] = totals.get(channel.name, 0) + int(channel.values[i])
    return totals

