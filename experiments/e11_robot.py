"""E11 (thesis §5.5, "Robot Experiments") in the pymunk physics world.

Four boxes of lengths 1, 2, 2, 3 with 2 coin cells each (the `robot` setting), height
limit 1, one question to a truthful user; the small blue box must end on level L of
the finished tower, L = 0..3:

  L = 0  -p robot_base=small (the blue box is the foundation), pgi, no preference file
  L >= 1 -p robot_base=large (the yellow box is the foundation), cpgi with
         tasks/prefs/blue_on_level_L.yaml

For every level and every shell mass (0: the model's own assumption that the coin is the
whole mass of a box; 0.01 kg: the task default, the thesis' real proportions) this
script plans with the thesis' protocol (N = M = 15, B = 1000 particles), simulates the
policy in the model (1000 episodes: the model's prediction), and runs --trials trials
in the pymunk world with a truthful user, each with its own seed (the world draws the
coins from the prior with it), exactly as `ipu run POLICY --world pymunk --seed S`
does, in-process. Every trial is also run in the model world with the same coins and
seed (the paired model prediction), and every configuration of the coins is run once in
physics (the physics success share under the exact prior, without sampling error).

    .venv/bin/python experiments/e11_robot.py                 # 200 trials, 2-9 min
    .venv/bin/python experiments/e11_robot.py --quick         # 20 trials, 200 episodes
    .venv/bin/python experiments/e11_robot.py --report-only   # tables, chart from e11.json

Planning (numba compilation, mostly) takes most of the time: 535 s wall on 2 cores with
an empty kernel cache, 128-394 s with a warm one; the physics trials take ~15 s per
condition.

Writes OUT/e11.json (all raw numbers), OUT/e11_table.md, OUT/e11_success.png, the
policies OUT/e11_policies/*.json (reproduce one trial with
`ipu run OUT/e11_policies/L2_shell0.01.json --world pymunk --seed S --log run.jsonl`)
and OUT/e11_logs/*.jsonl, the `ipu run --log` lines of a few trials where physics and
the model's prediction differ.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = "tasks/box_stacking.yaml"
LEVELS = (0, 1, 2, 3)
SHELLS = (0.0, 0.01)
BASE_PARAMS = ("setting=robot", "height_limit=1", "questions=1")
LOGS_PER_CONDITION = 3           # trial logs kept where physics and model differ


# ---------------------------------------------------------------- one condition

def condition_params(level: int, shell: float) -> list[str]:
    base = "small" if level == 0 else "large"
    return [*BASE_PARAMS, f"robot_base={base}", f"shell_mass={shell!r}"]


def prefs_file(level: int) -> str | None:
    return None if level == 0 else f"tasks/prefs/blue_on_level_{level}.yaml"


def policy_name(level: int, shell: float) -> str:
    return f"L{level}_shell{shell!r}"


def _cli_json(argv: list[str]) -> dict:
    """`ipu ARGV --json`, run as a user runs it; its JSON object."""
    import subprocess
    done = subprocess.run([sys.executable, "-m", "ipu.cli.main", *argv], capture_output=True,
                          text=True, cwd=ROOT)
    if done.returncode != 0:
        raise RuntimeError(f"ipu {' '.join(argv)} failed ({done.returncode}): {done.stderr}")
    return json.loads(done.stdout)


def run_condition(level: int, shell: float, trials: int, episodes: int, seed: int,
                  out: str) -> dict:
    """Plan, simulate in the model, run the physics trials of one (level, shell mass)."""
    os.chdir(ROOT)
    policy = str(Path(out) / "e11_policies" / f"{policy_name(level, shell)}.json")
    argv = ["plan", TASK]
    for p in condition_params(level, shell):
        argv += ["-p", p]
    if prefs_file(level):
        argv += ["--prefs", prefs_file(level)]
    argv += ["--solver", "cpgi" if level else "pgi", "--length", "15", "--width", "15",
             "--particles", "1000", "--seed", str(seed), "-o", policy, "--json"]
    t0 = time.perf_counter()
    plan = _cli_json(argv)
    plan["command"] = "ipu " + " ".join(argv)
    plan_wall = time.perf_counter() - t0
    model_sim = _cli_json(["simulate", policy, "--episodes", str(episodes), "--seed",
                           str(seed), "--json"])
    t0 = time.perf_counter()
    records, configs, logs = physics_trials(policy, level, trials, seed)
    cli_check = cli_compare(policy, next((r for r in records if r["differs"]), records[0]))
    placements = {k: v for k, v in step_analysis(records).items() if k != "mismatches"}
    placements["world_notes"] = sum(bool(st.get("notes")) for r in records for st in r["steps"])
    placements["not_at_rest"] = sum(any("still moving" in n for n in st.get("notes", []))
                                    for r in records for st in r["steps"])
    for r in records:                  # the steps of every trial are in its trace
        if not r["differs"]:
            del r["model_actions_list"]    # the same as the trace's actions
        r["trace"] = "; ".join(
            st["action"] + " -> " + st["obs"].replace(" ", "")
            + (f" (model: {st['predicted'].replace(' ', '')})"
               if st["obs"] != st["predicted"] else "")
            for st in r.pop("steps"))
    return {"cli_check": cli_check, "placements_trials": placements, "level": level, "shell_mass": shell, "params": condition_params(level, shell),
            "prefs": prefs_file(level), "policy": policy, "plan": plan,
            "plan_wall_s": round(plan_wall, 2), "model_simulate": model_sim,
            "trials": records, "configs": configs, "logs": logs,
            "trials_wall_s": round(time.perf_counter() - t0, 2)}


def cli_compare(policy: str, rec: dict) -> dict:
    """The same trial through `ipu run` in a subprocess: does it agree with the
    in-process run (success, actions, questions, surprises, replans, status)?"""
    import subprocess
    cmd = [str(ROOT / ".venv" / "bin" / "ipu"), "run", policy, "--world", "pymunk",
           "--seed", str(rec["seed"]), "--json"]
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
    if done.returncode != 0:
        return {"command": " ".join(cmd[1:]), "agrees": False, "error": done.stderr}
    cli = json.loads(done.stdout)
    keys = ("success", "actions", "questions", "surprises", "replans", "status")
    return {"command": "ipu " + " ".join(cmd[1:]), "seed": rec["seed"],
            "agrees": all(cli[k] == rec[k] for k in keys),
            "cli": {k: cli[k] for k in keys}}


class Recorder:
    """A world wrapper that keeps the state before every step (for the margin analysis)."""

    def __init__(self, world):
        self.world, self.pre = world, []

    def __getattr__(self, name):
        return getattr(self.world, name)

    def step(self, action):
        self.pre.append(self.world.state.copy())
        return self.world.step(action)


def physics_trials(policy: str, level: int, trials: int, seed: int):
    from ipu.app.policies import load_policy_model, replan_settings
    from ipu.app.worlds import make_world, true_state
    from ipu.runtime.execute import ModelWorld, TruthfulUser, execute

    doc, graph, model = load_policy_model(policy)
    settings = replan_settings(doc)
    names = list(model.layout.names)
    unknown = [s for s in model.hidden_slots if not _known_slot(model, s)]

    def one(trial_seed: int, hidden: str = ""):
        state = true_state(model, hidden, trial_seed)
        world = Recorder(make_world("pymunk", model, state, trial_seed))
        trial = execute(model, graph, world, TruthfulUser(), settings, trial_seed)
        twin = execute(model, graph, ModelWorld(model, state, trial_seed), TruthfulUser(),
                       settings, trial_seed)
        return state, world, trial, twin, record(model, names, level, state, world, trial,
                                                 twin, trial_seed)

    records, logs, kept = [], {}, 0
    for i in range(trials):
        s = seed + 1 + i
        _, _, trial, _, rec = one(s)
        records.append(rec)
        if rec["differs"] and kept < LOGS_PER_CONDITION:
            logs[str(s)] = trial.steps
            kept += 1
    configs = []
    for values in itertools.product(*(range(_domain(model, s)) for s in unknown)):
        hidden = ",".join(f"{names[s]}={v}" for s, v in zip(unknown, values))
        _, _, _, _, rec = one(seed + 1, hidden)
        rec["hidden_arg"] = hidden
        configs.append(rec)
    return records, configs, logs


def _known_slot(model, slot: int) -> bool:
    S = model.sample_initial(256, 12345)
    return len(set(int(v) for v in S[:, slot])) == 1


def _domain(model, slot: int) -> int:
    obj, prop = model.layout.slots[slot]
    lo, hi = model.task.objects[obj].domains[prop]
    return hi - lo + 1


def record(model, names, level, state, world, trial, twin, seed) -> dict:
    from ipu.app.trials import observation_totals
    hidden = {names[s].split(".")[0]: int(state[s]) for s in model.hidden_slots}
    final = world.world.state
    levels_state = {n.split(".")[0]: int(final[i]) for i, n in enumerate(names)
                    if n.endswith(".level")}
    poses = next((st["world"]["poses"] for st in reversed(trial.steps)
                  if st.get("world", {}).get("poses")), None)
    levels_poses = {n: int(p["level"]) for n, p in poses.items()} if poses else None
    blue = (levels_poses or levels_state)["robot_blue"]
    steps = []
    for st, pre in zip(trial.steps, world.pre):
        w = st.get("world", {})
        entry = {"action": st["action"], "obs": st["observation"],
                 "predicted": w.get("model_predicted", st["observation"]),
                 "replanned": st["replanned"]}
        if w.get("fell"):
            entry["fell"] = w["fell"]
        if w.get("notes"):
            entry["notes"] = w["notes"]
        if w.get("motion") == "put":
            m = margins(world.world, pre, w["body"], w["x"])
            entry["margins"] = m
            entry["fallen_rule"] = {"model": rule_fallen(m["model"]),
                                    "statics": rule_fallen(m["statics"])}
            entry["fallen_physics"] = len(w.get("fell") or {})
        steps.append(entry)
    success = bool(trial.success)
    met = blue == level
    marg = trial.belief.marginals()
    wrong = sorted(n for n, dist in marg.items()
                   if dist.get(int(state[names.index(n)]), 0.0) < 1e-9)
    return {"seed": seed, "hidden": hidden, "success": success, "status": _status(trial),
            "stopped": trial.stopped, "actions": trial.actions,
            "questions": trial.questions, "surprises": trial.surprises,
            "replans": trial.replans,
            "fallen": observation_totals(model, trial.steps).get("fallen", 0),
            "blue_level": blue, "constraint": met, "success_and_constraint": success and met,
            "final_levels": levels_poses or levels_state,
            "readback_agrees": levels_poses is None or levels_poses == levels_state,
            "wrong_belief": wrong,
            "model_success": bool(twin.success), "model_actions": twin.actions,
            "model_actions_list": [st["action"] for st in twin.steps],
            "differs": bool(success != twin.success
                            or [s["action"] for s in trial.steps]
                            != [s["action"] for s in twin.steps]),
            "steps": steps}


def _status(trial) -> str:
    from ipu.compiler.layout import STATUS_NAMES
    return "stopped" if trial.stopped else STATUS_NAMES[trial.status]


def margins(pworld, pre_state, body: str, x: float) -> dict:
    """For the tower the placement builds (before anything settles): per level k below
    the top, how far (in units) the centre of mass of the boxes above k lies inside the
    box on level k (negative: outside), by the model's rule (the coin is all the mass)
    and by statics with the shell mass (uniform shell plus coin)."""
    bodies = {b.name: b for b in pworld.map.bodies(pre_state)}
    tower = {b.name: [b.level, b.x] for b in bodies.values() if b.level >= 0}
    top = max(v[0] for v in tower.values())
    if body in tower:
        lv = tower[body][0]
        tower = {n: v for n, v in tower.items() if v[0] <= lv}
        tower[body] = [lv, x]
    else:
        tower[body] = [top + 1, x]
    by_level = sorted((v[0], n) for n, v in tower.items())
    model_m, phys_m = [], []
    for k, name in by_level:
        above = [n for lv, n in by_level if lv > k]
        if not above:
            break
        left, right = tower[name][1], tower[name][1] + bodies[name].width
        cm = sum(tower[n][1] + bodies[n].point_x for n in above) / len(above)
        mass = [bodies[n].shell_mass + bodies[n].point_mass for n in above]
        cp = sum((bodies[n].shell_mass * (tower[n][1] + bodies[n].width / 2)
                  + bodies[n].point_mass * (tower[n][1] + bodies[n].point_x))
                 for n in above) / sum(mass)
        model_m.append(round(min(cm - left, right - cm), 4))
        phys_m.append(round(min(cp - left, right - cp), 4))
    return {"model": model_m, "statics": phys_m}


def rule_fallen(m: list[float]) -> int:
    """Algorithm 1 on the margins of one placement: at the lowest level whose load is
    not strictly inside (margin <= 0, an exact edge falls) every box above it falls."""
    for k, v in enumerate(m):
        if v <= 1e-9:
            return len(m) - k
    return 0


def step_analysis(records: list[dict]) -> dict:
    """Over the placements of the given runs: how often the model's rule (coin only) and
    statics with the shell mass predict the number of boxes physics saw fall, and how
    close to an edge the model's rule put the loads."""
    puts = [st for r in records for st in r["steps"] if "margins" in st]
    out = {"placements": len(puts),
           "model_rule_matches_model_step": sum(st["fallen_rule"]["model"]
                                                == int(st["predicted"].split("=")[1])
                                                for st in puts),
           "model_rule_matches_physics": sum(st["fallen_rule"]["model"] == st["fallen_physics"]
                                             for st in puts),
           "statics_matches_physics": sum(st["fallen_rule"]["statics"] == st["fallen_physics"]
                                          for st in puts),
           "exact_edges": sum(any(abs(v) < 1e-9 for v in st["margins"]["model"])
                              for st in puts),
           "mismatches": []}
    stable = [min(st["margins"]["model"]) for st in puts if st["fallen_rule"]["model"] == 0]
    out["smallest_model_margin_of_a_stable_placement"] = min(stable) if stable else None
    seen = set()
    for st in puts:
        if st["fallen_rule"]["model"] != st["fallen_physics"]:
            key = (st["action"], json.dumps(st["margins"]))
            if key not in seen:
                seen.add(key)
                out["mismatches"].append({k: st[k] for k in ("action", "margins", "fallen_rule",
                                                             "fallen_physics")})
    return out


# ---------------------------------------------------------------- statistics

def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return (float("nan"), float("nan"))
    p = k / n
    d = 1 + z * z / n
    c = (p + z * z / (2 * n)) / d
    h = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return (max(0.0, c - h), min(1.0, c + h))


def summarize(cond: dict) -> dict:
    tr = cond["trials"]
    n = len(tr)
    k = sum(t["success"] for t in tr)
    sim = cond["model_simulate"]
    km = round(sim["success_rate"] * sim["episodes"])
    cfg = cond["configs"]
    return {"level": cond["level"], "shell_mass": cond["shell_mass"], "trials": n,
            "model_success": sim["success_rate"],
            "model_success_ci95": wilson(km, sim["episodes"]),
            "model_constraint": sim["constraint_rate"],
            "model_mean_actions": sim["mean_actions"],
            "model_mean_questions": sim["mean_questions"],
            "paired_model_success": sum(t["model_success"] for t in tr) / n,
            "physics_success": k / n, "physics_success_ci95": wilson(k, n),
            "physics_constraint": sum(t["constraint"] for t in tr) / n,
            "physics_success_and_constraint": sum(t["success_and_constraint"]
                                                  for t in tr) / n,
            "physics_mean_actions": sum(t["actions"] for t in tr) / n,
            "physics_mean_questions": sum(t["questions"] for t in tr) / n,
            "physics_surprises_per_trial": sum(t["surprises"] for t in tr) / n,
            "physics_replans_per_trial": sum(t["replans"] for t in tr) / n,
            "physics_fallen_per_trial": sum(t["fallen"] for t in tr) / n,
            "stopped_trials": sum(bool(t["stopped"]) for t in tr),
            "differing_trials": sum(t["differs"] for t in tr),
            "readback_disagreements": sum(not t["readback_agrees"] for t in tr),
            "configs": len(cfg),
            "configs_physics_success": sum(c["success"] for c in cfg) / len(cfg),
            "configs_model_success": sum(c["model_success"] for c in cfg) / len(cfg),
            "world_notes": cond["placements_trials"]["world_notes"],
            "wrong_final_belief_trials": sum(bool(t["wrong_belief"]) for t in tr),
            "placements_configs": step_analysis(cfg),
            "placements_trials": cond["placements_trials"],
            "cli_check": cond.get("cli_check")}


def pct(x: float) -> str:
    return f"{100 * x:.1f}"


def table(summaries: list[dict], meta: dict) -> str:
    by = {(s["level"], s["shell_mass"]): s for s in summaries}
    lines = [
        "# E11 in physics: results",
        "",
        f"Generated by `{meta['command']}` ({meta['trials']} physics trials per blue level and "
        f"shell mass, {meta['episodes']} model episodes, seed {meta['seed']}; "
        f"{meta['wall_s']:.0f} s wall). Raw numbers: `e11.json`; findings: `e11_findings.md`.",
        "",
        "Model: `ipu simulate` of the policy (the model's prediction). Physics: `ipu run "
        "--world pymunk` trials, coins drawn from the prior with the trial's seed, truthful "
        "user. Intervals are 95% Wilson intervals. *Exact prior*: every coin configuration "
        "run once in physics, weighted by its prior probability (the success share the "
        "sampled trials estimate; the physics world has no noise, so a trial's outcome "
        "depends on the coins only).",
        "",
        "| blue level | model success % | model constraint % | model actions | "
        "physics success % (shell 0) | physics success % (shell 0.01) | exact prior % "
        "(shell 0 / 0.01) | constraint % (0 / 0.01) | actions (0 / 0.01) | questions "
        "(0 / 0.01) | surprises per trial (0 / 0.01) | stopped trials (0 / 0.01) |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for L in LEVELS:
        a, b = by.get((L, 0.0)), by.get((L, 0.01))
        if a is None or b is None:
            continue
        lo, hi = b["model_success_ci95"]

        def ci(s):
            lo, hi = s["physics_success_ci95"]
            return f"{pct(s['physics_success'])} [{pct(lo)}, {pct(hi)}]"
        lines.append(
            f"| {L} | {pct(b['model_success'])} [{pct(lo)}, {pct(hi)}] | "
            f"{pct(b['model_constraint'])} | {b['model_mean_actions']:.2f} | {ci(a)} | {ci(b)} | "
            f"{pct(a['configs_physics_success'])} / {pct(b['configs_physics_success'])} | "
            f"{pct(a['physics_constraint'])} / {pct(b['physics_constraint'])} | "
            f"{a['physics_mean_actions']:.2f} / {b['physics_mean_actions']:.2f} | "
            f"{a['physics_mean_questions']:.2f} / {b['physics_mean_questions']:.2f} | "
            f"{a['physics_surprises_per_trial']:.2f} / {b['physics_surprises_per_trial']:.2f} | "
            f"{a['stopped_trials']} / {b['stopped_trials']} |")
    lines += ["", "Model columns are the same for both shell masses (the shell mass is a "
              "physics-only parameter; the two policies of a level are "
              + ("identical" if meta["graphs_identical"] else "NOT identical — see e11.json")
              + "). Constraint % is the share of trials whose final state has the blue box on "
              "its level (at level 0 it is the foundation, so always).", ""]
    return "\n".join(lines)


def placement_table(summaries: list[dict]) -> str:
    lines = ["## Placements: which rule predicts what physics does", "",
             "Over the placements of the per-configuration runs (each coin configuration "
             "once): how often the number of boxes that fell in physics equals what the "
             "model's rule predicts (Algorithm 1, the coin is all the mass) and what statics "
             "with the shell mass predicts (the same rule with the true centre of mass: "
             "uniform shell plus coin). *Margin*: how far inside its support the load's "
             "centre of mass lies, in units (5 cm). Exact edges: placements where the model's "
             "centre of mass lies exactly on an edge.", "",
             "| blue level | shell kg | placements | model rule = physics | statics = physics "
             "| exact edges | smallest model margin of a stable placement | world notes "
             "(trials) | trials ending with a wrong certain belief |",
             "|---|---|---|---|---|---|---|---|---|"]
    for s in summaries:
        a = s["placements_configs"]
        lines.append(f"| {s['level']} | {s['shell_mass']} | {a['placements']} | "
                     f"{a['model_rule_matches_physics']} | {a['statics_matches_physics']} | "
                     f"{a['exact_edges']} | "
                     f"{a['smallest_model_margin_of_a_stable_placement']} | "
                     f"{s['world_notes']} | {s['wrong_final_belief_trials']} |")
    lines.append("")
    return "\n".join(lines)


def config_table(conds: list[dict]) -> str:
    lines = ["## Per coin configuration (physics, one run each)", "",
             "S = tower complete, F = not, with the number of actions (questions included). "
             "Model: the model world with the same coins and seed. Physics: the placements "
             "made (questions left out); `→ OBS` marks a placement where physics showed OBS "
             "and the model, stepped from the same state with the true coins, predicted "
             "something else.", ""]
    for L in LEVELS:
        cs = {c["shell_mass"]: c for c in conds if c["level"] == L}
        if len(cs) < 2:
            continue
        lines += [f"### Blue level {L}", "",
                  "| coins | model | physics shell 0 | physics shell 0.01 |", "|---|---|---|---|"]
        for a, b in zip(cs[0.0]["configs"], cs[0.01]["configs"]):
            def cell(r):
                acts = ", ".join(s["action"] + (f" → {s['obs']}" if s["obs"] != s["predicted"]
                                                else "") for s in r["steps"]
                                 if not s["action"].startswith("ask"))
                return f"{'S' if r['success'] else 'F'} ({r['actions']} actions: {acts})"
            lines.append(f"| {a['hidden_arg']} | {'S' if a['model_success'] else 'F'} "
                         f"({a['model_actions']}) | {cell(a)} | {cell(b)} |")
        lines.append("")
    return "\n".join(lines)


def dump(x, indent: int = 0) -> str:
    """JSON with one line per trial record (a dict with a seed) and per small value."""
    pad, inner = " " * indent, " " * (indent + 1)
    if isinstance(x, dict) and "seed" not in x and len(json.dumps(x)) > 100:
        items = [f"{inner}{json.dumps(k)}: {dump(v, indent + 1).lstrip()}" for k, v in x.items()]
        return pad + "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(x, list) and len(json.dumps(x)) > 100:
        return pad + "[\n" + ",\n".join(dump(v, indent + 1) for v in x) + "\n" + pad + "]"
    return pad + json.dumps(x, separators=(", ", ": "))


def chart(summaries: list[dict], path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    by = {(s["level"], s["shell_mass"]): s for s in summaries}
    series = [("model (simulate)", lambda L: (by[(L, 0.01)]["model_success"],
                                              by[(L, 0.01)]["model_success_ci95"])),
              ("physics, shell 0", lambda L: (by[(L, 0.0)]["physics_success"],
                                              by[(L, 0.0)]["physics_success_ci95"])),
              ("physics, shell 0.01 kg", lambda L: (by[(L, 0.01)]["physics_success"],
                                                    by[(L, 0.01)]["physics_success_ci95"]))]
    fig, ax = plt.subplots(figsize=(6.4, 3.8), dpi=100)
    width = 0.26
    for i, (label, get) in enumerate(series):
        xs, ys, err = [], [], [[], []]
        for L in LEVELS:
            p, (lo, hi) = get(L)
            xs.append(L + (i - 1) * width)
            ys.append(100 * p)
            err[0].append(max(0.0, 100 * (p - lo)))
            err[1].append(max(0.0, 100 * (hi - p)))
        ax.bar(xs, ys, width, yerr=err, capsize=3, label=label)
    ax.set_xticks(list(LEVELS))
    ax.set_xlabel("level of the blue box in the finished tower")
    ax.set_ylabel("tower completed (%)")
    ax.set_ylim(0, 110)
    n = by[(0, 0.01)]["trials"]
    ax.set_title(f"E11: tower completed by blue level ({n} trials, 95% Wilson)", fontsize=11)
    ax.legend(loc="lower left", fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


# ---------------------------------------------------------------- main

def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=200, help="physics trials per condition")
    ap.add_argument("--episodes", type=int, default=None,
                    help="model episodes per policy (default 1000, 200 with --quick)")
    ap.add_argument("--quick", action="store_true", help="20 trials, 200 episodes")
    ap.add_argument("--out", default="docs/physics", help="folder for the results")
    ap.add_argument("--seed", type=int, default=0,
                    help="planning and simulation seed; trial i uses seed + 1 + i")
    ap.add_argument("--jobs", type=int, default=2, help="worker processes")
    ap.add_argument("--report-only", action="store_true",
                    help="rebuild the table and chart from OUT/e11.json, running nothing")
    args = ap.parse_args(argv)
    trials = 20 if args.quick and args.trials == 200 else args.trials
    episodes = args.episodes or (200 if args.quick else 1000)
    os.chdir(ROOT)
    out = Path(args.out)
    (out / "e11_policies").mkdir(parents=True, exist_ok=True)
    (out / "e11_logs").mkdir(parents=True, exist_ok=True)
    if args.report_only:
        raw = json.loads((out / "e11.json").read_text())
        return report(raw["conditions"], raw["meta"], out)
    start = time.perf_counter()
    jobs = [(L, s) for L in (3, 2, 1, 0) for s in SHELLS]
    conds = []
    with ProcessPoolExecutor(max_workers=args.jobs, mp_context=get_context("spawn")) as ex:
        futures = {ex.submit(run_condition, L, s, trials, episodes, args.seed, str(out)):
                   (L, s) for L, s in jobs}
        for f in futures:
            cond = f.result()
            conds.append(cond)
            print(f"blue level {cond['level']}, shell {cond['shell_mass']}: model "
                  f"{cond['model_simulate']['success_rate']:.3f}, physics "
                  f"{sum(t['success'] for t in cond['trials']) / trials:.3f} "
                  f"(plan {cond['plan_wall_s']} s, trials {cond['trials_wall_s']} s)",
                  file=sys.stderr)
    conds.sort(key=lambda c: (c["level"], c["shell_mass"]))
    wall = time.perf_counter() - start
    identical = {}
    for L in LEVELS:
        a, b = [json.loads(Path(c["policy"]).read_text()) for c in conds if c["level"] == L]
        identical[str(L)] = a["graph"] == b["graph"] and a["actions"] == b["actions"]
    for c in conds:
        for s, steps in c.pop("logs").items():
            p = out / "e11_logs" / f"{policy_name(c['level'], c['shell_mass'])}_seed{s}.jsonl"
            p.write_text("".join(json.dumps(st, sort_keys=True) + "\n" for st in steps))
    command = "python experiments/e11_robot.py" + " ".join(
        [""] + (argv if argv is not None else sys.argv[1:]))
    meta = {"command": command.strip(), "git": git_state(), "trials": trials,
            "episodes": episodes,
            "seed": args.seed, "wall_s": round(wall, 1), "jobs": args.jobs,
            "graphs_identical_across_shell_mass": identical,
            "graphs_identical": all(identical.values())}
    return report(conds, meta, out)


def git_state() -> dict:
    """The commit the results come from, and the files that differed from it."""
    import subprocess

    def git(*a):
        done = subprocess.run(["git", *a], capture_output=True, text=True, cwd=ROOT)
        return done.stdout.strip() if done.returncode == 0 else None
    status = git("status", "--short", "--untracked-files=no")
    return {"head": git("rev-parse", "HEAD"),
            "modified": status.splitlines() if status else []}


def report(conds: list[dict], meta: dict, out: Path) -> int:
    summaries = [summarize(c) for c in conds]
    (out / "e11.json").write_text(dump({"meta": meta, "summary": summaries,
                                        "conditions": conds}) + "\n")
    (out / "e11_table.md").write_text(table(summaries, meta) + "\n"
                                      + placement_table(summaries) + "\n" + config_table(conds))
    chart(summaries, out / "e11_success.png")
    print(table(summaries, meta))
    print(f"wall {meta['wall_s']:.0f} s", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
