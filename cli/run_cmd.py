"""`ipu run`: execute a policy once against a world, asking a user the policy's questions,
tracking the belief, replanning when the graph cannot be followed; keep what was learnt."""

from __future__ import annotations

import os
import select
import sys
import time
from pathlib import Path

from ipu.app.policies import replan_settings
from ipu.app.simulation import policy_of
from ipu.app.trials import trial_summary
from ipu.app.worlds import make_world, true_state

from .plan_cmd import add_online_budget, load_policy_model
from .commands import seconds, seed, unwritable
from .messages import EXIT_OK, bad_input, print_json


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
    add_online_budget(p, "the policy file's")
    p.add_argument("--json", action="store_true")
    p.set_defaults(run=run_run)


def run_run(args) -> int:
    from ipu.hardware import ArmError
    from ipu.runtime.knowledge import read_knowledge
    from ipu.runtime.pgi import SettingsError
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
        settings = replan_settings(doc)
        policy = policy_of(model, doc, graph, args.seed, args.time_per_step,
                           args.trials_per_step)
    except SettingsError as exc:
        return bad_input(f"{args.policy}: solver.settings: {exc}",
                         "plan again with `ipu plan TASK -o FILE`")
    try:
        world = make_world(args.world, model, state, args.seed, _link(args))
    except ArmError as exc:                      # the robot bridge is unreachable or refuses
        return bad_input(f"--world {args.world}: {exc}", getattr(exc, "hint", None) or
                         "is the bridge running and is this its address? `ipu bridge --port "
                         "P` starts a simulated one")
    if isinstance(user, TerminalUser):
        user.state = world.observed
    frames = _frames(world) if args.render else None
    log = JsonLinesLog(Path(args.log)) if args.log else None
    show = _steps(None if args.json else _printer(model), frames,
                  log.write if log else None)
    try:
        trial = execute(model, policy, world, user, settings, args.seed, on_step=show,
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
    summary = trial_summary(model, trial, args.world, args.log, args.knowledge, args.render)
    if args.json:
        print_json(summary)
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


def _link(args):
    """The link settings of a tcp world, from the options."""
    from ipu.hardware.tcp_arm import LinkSettings
    return LinkSettings(command_timeout=args.command_timeout, token=args.token)


def _frames(world):
    from ipu.app.pymunk_world import Frames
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
        from ipu.app.tcp_world import parse_address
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


def _printer(model):
    def show(step):
        mark = "  (replanned: " + step["replanned"] + ")" if step["replanned"] else ""
        print(f"{step['t']:3d}  {step['action']:<28} → {step['observation']}{mark}")
    return show
