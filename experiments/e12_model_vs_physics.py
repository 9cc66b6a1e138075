"""E12: how often the discrete box-stacking model (thesis Algorithm 1) predicts what the
pymunk world does, and why it does not when it does not.

    .venv/bin/python experiments/e12_model_vs_physics.py            # full run (docs/physics)
    .venv/bin/python experiments/e12_model_vs_physics.py --quick    # a small run, for a look

For every setting (basic with 2..6 boxes, robot with the large and the small foundation)
and every shell mass (0, 0.01 = the coin, 0.03 kg), random reachable states are drawn
with the project's own ``ipu.runtime.agreement.random_states`` (random legal walks of up
to 8 placements from the prior, the defaults of ``ipu agreement``), duplicates removed
(a *tower* is a state without its step counter), and every legal ``place`` action in
every tower is taken once in the model and once in a pymunk world built from the same
state with ``ipu.runtime.agreement.measure`` and ``ipu.app.pymunk_world.arm_factory``:
exactly what ``ipu agreement TASK -p ... --actions place`` does. The same towers are used
for all three shell masses (the model does not depend on them), so the columns pair up.

The disagreements are then explained with exact static arithmetic (fractions) on the
configuration right after the placement (the state with the placed box set down, nothing
fallen yet): the model's rule is recomputed and must reproduce the model's observation
(checked for every case), and seven variants of it are computed, each changing one, two or
three of its choices:

    mass   coin  the coin is the whole mass of a box (the model)
           real  the shell's mass too, spread evenly (what pymunk simulates)
    order  stop  the lowest level whose load is off-centre decides; everything above it
                 falls, and nothing else is checked (the model)
           peel  the highest such level goes first: the boxes above it fall, the rest is
                 checked again, until it stands (the top of the tower topples first)
    edge   falls a load exactly above an edge falls (the model)
           holds it stands

A disagreement is put in the class of the smallest change that reproduces the world's
number of fallen boxes ("order", "mass", "edge", "order + mass", ...; "order or mass"
when either single change does). When none of the eight rules reproduces it, the class is
"dynamics": more fell than any rule says, fewer than any, or a number between the rules
(part of an unstable stack falls, not the part either order names). Those are static
predictions compared with a dynamic simulation, not a proof of a cause;
docs/physics/e12_findings.md shows examples of each.

Two more checks per tower and placement, neither of which changes a measured result:
each tower is built in pymunk and left alone to settle (does the model's tower stand at
all?), and after each measured placement the world is settled once more (is the tower
that was read back at rest?). Results are deterministic for a seed; the worker pool
(--workers) only splits the towers into chunks.

Outputs in --out: e12.json (every count), e12_table.md (the tables) and, in a full run,
the pictures listed in PICTURES; --cases FILE writes every placement as JSON lines.
"""

from __future__ import annotations

import argparse
import json
import math
import multiprocessing as mp
import sys
import time
from collections import Counter
from fractions import Fraction as F
from itertools import product
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
TASK = ROOT / "tasks" / "box_stacking.yaml"

# name, task parameters, boxes, random states to draw (full run). The small settings have
# few reachable towers (basic 2: 2, basic 3: 12, basic 4: 80, robot: 296, robot small: 88
# with walks of up to 8 placements), and these draws reach all of them; basic 5 and 6 are
# sampled, with enough draws that the settings hold >= 2,000 distinct towers together.
SETTINGS = [
    ("basic2", ["boxes=2"], 2, 400),
    ("basic3", ["boxes=3"], 3, 400),
    ("basic4", ["boxes=4"], 4, 4000),
    ("basic5", ["boxes=5"], 5, 12000),
    ("basic6", ["boxes=6"], 6, 14000),
    ("robot", ["setting=robot"], 4, 10000),
    ("robot_small", ["setting=robot", "robot_base=small"], 4, 4000),
]
QUICK_DRAWS = 150
SHELLS = ["0", "0.01", "0.03"]          # kg; the coin is 0.01 kg (the task's default)
WALK = 8
CHUNK = 60                              # towers per job for the worker pool
# (setting, shell, how): pictures of "worst" disagreements (largest difference in fallen
# boxes, as `ipu agreement --worst` picks them) and of the first case of a class.
PICTURES = [
    ("basic5", "0.01", "worst", 1),
    ("basic6", "0", "worst", 1),
    ("robot_small", "0.03", "worst", 1),
    ("basic6", "0", "class", "dynamics: more fell than any rule"),
    ("basic5", "0", "class", "order or edge"),
    ("basic6", "0.01", "class", "dynamics: between the rules"),
    ("basic6", "0.01", "class", "edge"),
    ("basic5", "0.03", "class", "mass"),
]
RULES = {f"{m}/{o}/{e}": (m, o, e)
         for m, o, e in product(("coin", "real"), ("stop", "peel"), ("falls", "holds"))}
MODEL_RULE = "coin/stop/falls"

_MODELS: dict = {}                      # (setting, shell) -> (task IR, model); filled before fork


# ---------------------------------------------------------------- the project's code

def load(params: list[str], shell: str):
    """Task IR and model, loaded and compiled as `ipu agreement` does."""
    from ipu.app.tasks import compile_checked, load_checked
    _, task = load_checked(str(TASK), [*params, f"shell_mass={shell}"])
    return task, compile_checked(task, str(TASK))


def towers(model, draws: int, seed: int):
    """Distinct running states from random_states, first occurrence kept, in draw order;
    two states that differ only in the step counter are the same tower."""
    from ipu.runtime.agreement import random_states
    n_props = len(model.layout.slots)
    seen, times = {}, Counter()
    for s in random_states(model, draws, seed, WALK, {"place"}):
        key = tuple(int(v) for v in s[:n_props])
        seen.setdefault(key, s)
        times[key] += 1
    return list(seen.values()), [times[k] for k in seen]


def fallen(model, obs) -> int | None:
    if obs is None:
        return None
    name = model.describe_obs(obs)           # "fallen=k"
    return int(name.split("=", 1)[1])


# ---------------------------------------------------------------- exact statics

def _fr(v: float) -> F:
    return F(repr(float(v)))                 # 0.01 -> 1/100, 1.5 -> 3/2: the decimal as written


def after_placement(bodies, ground):
    """(level, left edge) of every body right after place(b, x), before anything falls,
    and the bodies brushed off a moved tower box (they count as fallen in both worlds)."""
    b, x = ground.args
    conf = {o.obj: [o.level, _fr(o.x)] for o in bodies}
    brushed = []
    level = conf[b][0]
    if level == -1:
        conf[b] = [max(lv for lv, _ in conf.values()) + 1, F(x)]
    else:
        for o in conf:
            if conf[o][0] > level:
                brushed.append(o)
                conf[o] = [-1, F(0)]
        conf[b][1] = F(x)
    return conf, brushed


def _weight(o, mass: str) -> tuple[F, F]:
    """(mass, mass · centre of gravity from the left edge); coin-only masses are 1."""
    if mass == "coin":
        return F(1), _fr(o.point_x)
    shell, coin = _fr(o.shell_mass), _fr(o.point_mass)
    return shell + coin, shell * _fr(o.width) / 2 + coin * _fr(o.point_x)


def margins(bodies, conf, mass: str):
    """Per level k (bottom-up): the load above k as (centre of gravity, left, right edge of
    the level-k box), exact."""
    spec = {o.obj: o for o in bodies}
    tower = sorted((lv, o) for o, (lv, _) in conf.items() if lv >= 0)
    by = dict(tower)
    top = tower[-1][0]
    out = []
    for k in range(top):
        above = [by[j] for j in range(k + 1, top + 1)]
        w = [_weight(spec[o], mass) for o in above]
        m = sum(a for a, _ in w)
        cog = sum(a * conf[o][1] + b for o, (a, b) in zip(above, w)) / m
        left = conf[by[k]][1]
        out.append((cog, left, left + _fr(spec[by[k]].width)))
    return out


def predict(bodies, conf, mass: str, order: str, edge: str) -> int:
    """Boxes that fall from the tower under one static rule (brushed ones not counted)."""
    conf = {o: list(v) for o, v in conf.items()}
    gone = 0
    while True:
        tower = sorted((lv, o) for o, (lv, _) in conf.items() if lv >= 0)
        by, top = dict(tower), tower[-1][0]
        if top == 0:
            return gone
        fails = [k for k, (c, lo, hi) in enumerate(margins(bodies, conf, mass))
                 if not ((lo < c < hi) if edge == "falls" else (lo <= c <= hi))]
        if not fails:
            return gone
        k = fails[0] if order == "stop" else fails[-1]
        for j in range(k + 1, top + 1):
            conf[by[j]][0] = -1
            gone += 1
        if order == "stop":
            return gone


def on_edge(bodies, conf, mass: str) -> bool:
    return any(c in (lo, hi) for c, lo, hi in margins(bodies, conf, mass))


def failing(bodies, conf, mass: str) -> list[list]:
    """The levels whose load is not strictly inside, as [level, "edge" | "out"]."""
    return [[k, "edge" if c in (lo, hi) else "out"]
            for k, (c, lo, hi) in enumerate(margins(bodies, conf, mass))
            if not lo < c < hi]


def pivot_aligned(bodies, conf, mass: str) -> bool | None:
    """Whether the edge the top part tips over (the highest failing level's box, on the
    side its load leaves) is straight above an edge of a box lower down; None when no
    level fails."""
    levels = margins(bodies, conf, mass)
    bad = [k for k, (c, lo, hi) in enumerate(levels) if not lo < c < hi]
    if not bad:
        return None
    c, lo, hi = levels[bad[-1]]
    pivot = lo if c <= lo else hi
    spec = {o.obj: o for o in bodies}
    below = [(x, x + _fr(spec[o].width)) for o, (lv, x) in conf.items() if 0 <= lv < bad[-1]]
    return any(pivot in edges for edges in below)


def classify(preds: dict[str, int], world: int | None, same_obs: bool, stopped: bool) -> str:
    """The smallest change to the model's rule that gives pymunk's count ("a or b": either
    change alone does; "a + b": both are needed), else a "dynamics" class."""
    if stopped:
        return "world stopped"
    if same_obs:
        return "same count, other state"
    best = None
    for name, (m, o, e) in RULES.items():
        if preds[name] != world:
            continue
        changed = " + ".join(dim for dim, v in (("order", o != "stop"), ("mass", m != "coin"),
                                                 ("edge", e != "falls")) if v)
        size = changed.count("+") + 1
        if best is None or size < best[0]:
            best = (size, [changed])
        elif size == best[0]:
            best[1].append(changed)
    if best is not None:
        dims = ["order", "mass", "edge"]
        return " or ".join(sorted(best[1], key=lambda c: [dims.index(d)
                                                          for d in c.split(" + ")]))
    if world > max(preds.values()):
        return "dynamics: more fell than any rule"
    if world < min(preds.values()):
        return "dynamics: fewer fell than any rule"
    return "dynamics: between the rules"


# ---------------------------------------------------------------- the measurement

class _Recorder:
    """The arm arm_factory builds, with every command's ArmResult kept (for whether the
    world came to rest and where bodies ended); the physics is not touched."""

    def __init__(self, arm, log: list):
        self.arm, self.world, self.log = arm, arm.world, log

    def put(self, body, x):
        return self._keep(self.arm.put(body, x))

    def store(self, body):
        return self._keep(self.arm.store(body))

    def home(self):
        return self._keep(self.arm.home())

    def poses(self):
        return self.arm.poses()

    def _keep(self, result):
        self.log.append((result, self))
        return result


def resettle(entry) -> int:
    """After the command: settle the world once more (nothing else) and count the bodies
    whose tower level changes. Non-zero means the read-back tower was not at rest, e.g.
    a box left resting on a fallen box that tidy() then took away. Runs after the case
    was measured, so it changes no result."""
    if entry is None:
        return 0
    world = entry[1].world
    before = world.levels()
    world.settle()
    after = world.levels()
    return sum(before[n] != after[n] for n in before)


def stands(task, wmap, make_arm, state) -> bool:
    """Whether the tower of ``state``, built in pymunk and left alone, keeps every body
    on its level (no action; the world settles as it does after a command)."""
    bodies = wmap.bodies(state)
    arm = make_arm(bodies, wmap.unit)
    arm.world.settle()
    levels = arm.world.levels()
    return all(levels[b.name] == b.level for b in bodies)


def run_job(job):
    """One chunk of towers of one setting × shell mass: measure, then explain each case."""
    from ipu.app.pymunk_world import arm_factory
    from ipu.compiler.world_state import WorldMap
    from ipu.hardware import ArmError
    from ipu.runtime.agreement import measure
    setting, shell, first, states, seed = job
    task, model = _MODELS[(setting, shell)]
    wmap, factory, log = WorldMap(task), arm_factory(task.world), []
    unit = wmap.unit

    tower_info = []
    for i, s in enumerate(states):
        bodies = wmap.bodies(s)
        conf = {o.obj: [o.level, _fr(o.x)] for o in bodies}
        ok = {m: all(lo < c < hi for c, lo, hi in margins(bodies, conf, m))
              for m in ("coin", "real")}
        if not ok["coin"]:
            raise AssertionError(f"{setting}: a reachable tower the model would topple: "
                                 f"{model.describe_state(s)}")
        tower_info.append({"tower": first + i, "static_real": ok["real"],
                           "pymunk": stands(task, wmap, factory, s)})

    per_case = []
    def on_case(case):
        entry = log[-1] if log else None
        per_case.append((None if entry is None else entry[0], resettle(entry)))
        log.clear()

    result = measure(model, lambda bodies, u: _Recorder(factory(bodies, u), log), states,
                     seed, {"place"}, (ArmError,), on_case=on_case)
    index = {id(s): i for i, s in enumerate(states)}
    out = []
    for c, (arm_result, moved_later) in zip(result.cases, per_case):
        ground = task.ground_actions[c.action]
        bodies = wmap.bodies(c.state)
        conf, brushed = after_placement(bodies, ground)
        preds = {n: predict(bodies, conf, *r) + len(brushed) for n, r in RULES.items()}
        m, w = fallen(model, c.model_obs), fallen(model, c.world_obs)
        if preds[MODEL_RULE] != m:
            raise AssertionError(f"{setting}: the static recomputation of the model says "
                                 f"{preds[MODEL_RULE]} fall, the model {m}: "
                                 f"{model.describe_state(c.state)} {ground.name}")
        same_obs = c.world_obs == c.model_obs
        info = tower_info[index[id(c.state)]]
        off_grid = 0.0
        if arm_result is not None:
            off_grid = max([abs(p.left / unit - round(p.left / unit))
                            for p in arm_result.poses.values() if p.level >= 0] or [0.0])
        out.append({
            "tower": info["tower"], "action": int(c.action), "model": m, "world": w,
            "agrees": bool(c.agrees), "same_obs": bool(same_obs), "stopped": c.stopped,
            "distance": float(c.distance), "preds": preds,
            "edge_coin": on_edge(bodies, conf, "coin"),
            "fails_coin": failing(bodies, conf, "coin"),
            "fails_real": failing(bodies, conf, "real"),
            "pivot_aligned": pivot_aligned(bodies, conf, "real"),
            "start_stands": info["pymunk"],
            "at_rest": None if arm_result is None else bool(arm_result.at_rest),
            "off_grid": round(off_grid, 4),
            "moved_on_resettle": moved_later,
            "class": None if c.agrees else classify(preds, w, same_obs,
                                                    c.stopped is not None)})
    return setting, shell, first, out, tower_info


def tower_summary(info) -> dict:
    """Do the model's reachable towers stand, statically with real masses and in pymunk?"""
    pairs = Counter((t["static_real"], t["pymunk"]) for t in info)
    return {"towers": len(info),
            "static_real_stands": sum(t["static_real"] for t in info),
            "pymunk_stands": sum(t["pymunk"] for t in info),
            "static_stands_pymunk_falls": pairs[(True, False)],
            "static_falls_pymunk_stands": pairs[(False, True)],
            "pymunk_falls_towers": [t["tower"] for t in info if not t["pymunk"]][:50]}


def wilson(k: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    if n == 0:
        return (0.0, 1.0)
    p = k / n
    d = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / d
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / d
    return max(0.0, centre - half), min(1.0, centre + half)


def summarise(cases, n_towers: int, draws: int, times=None) -> dict:
    n = len(cases)
    agree = sum(c["agrees"] for c in cases)
    wrong = [c for c in cases if not c["agrees"]]
    pess = sum(c["world"] is not None and c["model"] > c["world"] for c in wrong)
    opt = sum(c["world"] is not None and c["model"] < c["world"] for c in wrong)
    confusion = Counter((c["model"], "stopped" if c["world"] is None else c["world"])
                        for c in cases)
    rule_hits = {name: sum(c["preds"][name] == c["world"] for c in cases) for name in RULES}
    edge_cases = [c for c in cases if c["preds"][MODEL_RULE] != c["preds"]["coin/stop/holds"]]
    lo, hi = wilson(agree, n)
    single_edge = [c for c in cases if len(c["fails_coin"]) == 1
                   and c["fails_coin"][0][1] == "edge"]
    weighted = None
    if times is not None:                 # every draw counted
        weighted = {"cases": sum(times[c["tower"]] for c in cases),
                    "agree": sum(times[c["tower"]] for c in cases if c["agrees"])}
        weighted["share"] = weighted["agree"] / max(weighted["cases"], 1)
    return {
        "draws": draws, "towers": n_towers, "cases": n, "agree": agree,
        "share": agree / n if n else None, "wilson95": [lo, hi],
        "same_observation": sum(c["same_obs"] for c in cases),
        "stopped": sum(c["stopped"] is not None for c in cases),
        "model_pessimistic": pess, "model_optimistic": opt,
        "same_count_other_state": len(wrong) - pess - opt
        - sum(c["stopped"] is not None for c in wrong),
        "confusion": [{"model": f"fallen={m}", "world": w if w == "stopped" else f"fallen={w}",
                       "count": k} for (m, w), k in sorted(confusion.items(), key=str)],
        "classes": dict(Counter(c["class"] for c in wrong).most_common()),
        "not_at_rest": sum(c["at_rest"] is False for c in cases),
        "read_back_tower_moves_on_resettle": sum(c["moved_on_resettle"] > 0 for c in cases),
        "read_back_tower_moves_on_resettle_agreeing": sum(
            c["moved_on_resettle"] > 0 and c["agrees"] for c in cases),
        "off_grid_over_0.25": sum(c["off_grid"] > 0.25 for c in cases),
        "off_grid_max": max([c["off_grid"] for c in cases] or [0.0]),
        "start_tower_falls": sum(not c["start_stands"] for c in cases),
        "disagreements_from_fallen_start_towers": dict(Counter(
            c["class"] for c in wrong if not c["start_stands"]).most_common()),
        "anything_falls": {
            "both_nothing": sum(c["model"] == 0 and c["world"] == 0 for c in cases),
            "model_nothing_world_some": sum(c["model"] == 0 and c["world"] != 0 for c in cases),
            "model_some_world_nothing": sum(c["model"] != 0 and c["world"] == 0 for c in cases),
            "both_some": sum(c["model"] != 0 and c["world"] not in (0, None) for c in cases)},
        "rule_matches_world": rule_hits,
        "per_draw": weighted,
        "single_edge_level": {
            "cases": len(single_edge),
            "world_as_model": sum(c["world"] == c["model"] for c in single_edge),
            "world_as_edge_holds": sum(c["world"] == c["preds"]["coin/stop/holds"]
                                       for c in single_edge)},
        "dynamics_more_fell_pivot_aligned": sum(
            bool(c["pivot_aligned"]) for c in wrong
            if c["class"] == "dynamics: more fell than any rule"),
        "pivot_aligned_cases": sum(bool(c["pivot_aligned"]) for c in cases),
        "pivot_aligned_more_fell": sum(bool(c["pivot_aligned"]) and c["world"] is not None
                                       and c["world"] > c["preds"]["real/peel/falls"]
                                       for c in cases),
        "pivot_not_aligned_cases": sum(c["pivot_aligned"] is False for c in cases),
        "pivot_not_aligned_more_fell": sum(c["pivot_aligned"] is False and c["world"] is not None
                                           and c["world"] > c["preds"]["real/peel/falls"]
                                           for c in cases),
        "model_hinges_on_edge": {
            "cases": len(edge_cases),
            "world_as_model": sum(c["world"] == c["model"] for c in edge_cases),
            "world_as_edge_holds": sum(c["world"] == c["preds"]["coin/stop/holds"]
                                       for c in edge_cases)},
    }


# ---------------------------------------------------------------- pictures

def picture(setting: str, shell: str, state, action: int, seed: int, path: Path,
            caption: str) -> None:
    """Before, the moment the arm lets go, three moments of the fall, settled (before the
    fallen boxes are put back) and the read-back: one run of the same PhysicalWorld and
    arm_factory that `ipu agreement` uses, with the physics steps watched, not changed."""
    from ipu.app.pymunk_world import arm_factory
    from ipu.hardware import draw, save
    from ipu.runtime.physical import PhysicalWorld
    task, model = _MODELS[(setting, shell)]
    world = PhysicalWorld(model, state, seed, arm_factory(task.world))
    bw = world.arm.world
    shots = [(bw.snapshot(), "before")]
    space, step, tidy = bw.space, bw.space.step, bw.tidy
    released = {}

    def watched_step(dt):
        step(dt)
        if bw.held is None:
            n = released.setdefault("n", 0)
            if n in (0, 60, 120, 240):
                shots.append((bw.snapshot(), "released" if n == 0 else f"{n / 240:.2f} s later"))
            released["n"] = n + 1

    def watched_tidy():
        shots.append((bw.snapshot(), f"settled after {released.get('n', 0) / 240:.2f} s"))
        return tidy()

    space.step, bw.tidy = watched_step, watched_tidy
    try:
        obs = model.describe_obs(world.step(action)[0])
    finally:
        space.step, bw.tidy = step, tidy
    shots.append((bw.snapshot(), f"read back: {obs}"))
    edge = bw.settings.storage_x
    near = [b for shot, _ in shots for b in shot if not b.stored]
    xs = [x for b in near for x, _ in b.corners]
    ys = [0.0] + [y for b in near for _, y in b.corners]
    pad = 0.06 * max(max(xs) - min(xs), max(ys) - min(ys))
    view = (min(xs) - pad, min(ys) - pad, max(xs) + pad, max(ys) + pad)
    frames = [draw(shot, f"{i + 1}. {cap}", size=(420, 300), view=view, storage_x=edge)
              for i, (shot, cap) in enumerate(shots)]
    from PIL import Image, ImageDraw, ImageFont
    sheet_path = path.with_suffix(".png")
    save(frames, sheet_path)
    sheet = Image.open(sheet_path).convert("RGB")
    band = Image.new("RGB", (sheet.width, 22), (255, 255, 255))
    ImageDraw.Draw(band).text((6, 5), caption, fill=(0, 0, 0), font=ImageFont.load_default())
    out = Image.new("RGB", (sheet.width, sheet.height + 22), (255, 255, 255))
    out.paste(band, (0, 0))
    out.paste(sheet, (0, 22))
    out = out.convert("P", palette=Image.ADAPTIVE, colors=64)
    out.save(sheet_path, optimize=True)


# ---------------------------------------------------------------- report

def table(results: dict, settings) -> str:
    rows = ["| setting | boxes | shell mass (kg) | towers | placements | agreement % "
            "(95% Wilson) | model pessimistic % | model optimistic % |",
            "|---|---:|---:|---:|---:|---|---:|---:|"]

    def row(name, boxes, shell, r):
        n = r["cases"]
        lo, hi = r["wilson95"]
        rows.append(f"| {name} | {boxes} | {shell} | {r['towers']} | {n} | "
                    f"{100 * r['share']:.1f} ({100 * lo:.1f}–{100 * hi:.1f}) | "
                    f"{100 * r['model_pessimistic'] / n:.1f} | "
                    f"{100 * r['model_optimistic'] / n:.1f} |")

    for shell in SHELLS:
        for name, _, boxes, _ in settings:
            row(name, boxes, shell, results["runs"][name][shell])
        row("**all**", "2–6", shell, results["pooled"][shell])
    return "\n".join(rows) + "\n"


def yes_no_table(results: dict, settings) -> str:
    rows = ["| setting | shell mass (kg) | agreement % per draw | "
            "'anything falls?' agreement % | model: nothing falls, pymunk: some | "
            "model: some fall, pymunk: nothing |", "|---|---:|---:|---:|---:|---:|"]
    for shell in SHELLS:
        for name, *_ in settings + [("**all**",)]:
            r = results["pooled"][shell] if name == "**all**" else results["runs"][name][shell]
            y = r["anything_falls"]
            n = r["cases"]
            rows.append(f"| {name} | {shell} | {100 * r['per_draw']['share']:.1f} | "
                        f"{100 * (y['both_nothing'] + y['both_some']) / n:.1f} | "
                        f"{y['model_nothing_world_some']} | {y['model_some_world_nothing']} |")
    return "\n".join(rows) + "\n"


def class_table(results: dict) -> str:
    pooled = results["pooled"]
    names = sorted({k for shell in SHELLS for k in pooled[shell]["classes"]},
                   key=lambda k: -sum(pooled[s]["classes"].get(k, 0) for s in SHELLS))
    rows = ["| class of disagreement | " + " | ".join(f"shell {s} kg" for s in SHELLS) + " |",
            "|---|" + "---:|" * len(SHELLS)]
    for k in names:
        rows.append(f"| {k} | " + " | ".join(str(pooled[s]["classes"].get(k, 0))
                                             for s in SHELLS) + " |")
    rows.append("| **all disagreements** | " + " | ".join(
        str(pooled[s]["cases"] - pooled[s]["agree"]) for s in SHELLS) + " |")
    return "\n".join(rows) + "\n"


def rule_table(results: dict) -> str:
    pooled = results["pooled"]
    rows = ["| static rule (mass/order/edge) | " + " | ".join(f"shell {s} kg" for s in SHELLS)
            + " |", "|---|" + "---:|" * len(SHELLS)]
    for name in RULES:
        label = f"{name} (the model)" if name == MODEL_RULE else name
        rows.append(f"| {label} | " + " | ".join(
            f"{100 * pooled[s]['rule_matches_world'][name] / pooled[s]['cases']:.1f}"
            for s in SHELLS) + " |")
    return "\n".join(rows) + "\n"


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--quick", action="store_true",
                   help=f"{QUICK_DRAWS} draws per setting instead of the full counts, no "
                   "pictures unless --pictures")
    p.add_argument("--out", default=str(ROOT / "docs" / "physics"), help="output folder")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--pictures", action="store_true", help="draw pictures in a --quick run")
    p.add_argument("--no-pictures", action="store_true")
    p.add_argument("--cases", metavar="FILE",
                   help="also write every case (one JSON object a line) to FILE")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    started = time.time()

    settings = [(n, par, b, QUICK_DRAWS if args.quick else d) for n, par, b, d in SETTINGS]
    tower_lists, multiplicity = {}, {}
    for name, params, _, draws in settings:
        for shell in SHELLS:
            _MODELS[(name, shell)] = load(params, shell)
        base, times = towers(_MODELS[(name, SHELLS[0])][1], draws, args.seed)
        multiplicity[name] = times
        for shell in SHELLS[1:]:                  # the model ignores the shell: same towers
            again, _ = towers(_MODELS[(name, shell)][1], draws, args.seed)
            assert len(again) == len(base) and all((a == b).all() for a, b in zip(again, base))
        tower_lists[name] = base
        print(f"{name}: {len(base)} distinct towers from {draws} draws", file=sys.stderr)

    print(f"models and towers ready after {time.time() - started:.0f} s", file=sys.stderr)
    jobs = [(name, shell, i, tower_lists[name][i:i + CHUNK], args.seed)
            for name, _, _, _ in settings for shell in SHELLS
            for i in range(0, len(tower_lists[name]), CHUNK)]
    boxes = {n: b for n, _, b, _ in settings}
    jobs.sort(key=lambda j: -len(j[3]) * boxes[j[0]] ** 2)     # longest first, for the pool
    collected: dict = {}
    tower_checks: dict = {}
    ctx = mp.get_context("fork")
    with ctx.Pool(args.workers) as pool:
        for k, (name, shell, first, cases, info) in enumerate(
                pool.imap_unordered(run_job, jobs), 1):
            collected[(name, shell, first)] = cases
            tower_checks[(name, shell, first)] = info
            if k % 20 == 0 or k == len(jobs):
                print(f"  {k}/{len(jobs)} jobs, {time.time() - started:.0f} s", file=sys.stderr)

    runs, all_cases = {}, {}
    for name, _, _, draws in settings:
        runs[name] = {}
        for shell in SHELLS:
            firsts = sorted(f for (n, s, f) in collected if n == name and s == shell)
            cases = [c for f in firsts for c in collected[(name, shell, f)]]
            all_cases[(name, shell)] = cases
            runs[name][shell] = summarise(cases, len(tower_lists[name]), draws,
                                          multiplicity[name])
            info = [t for f in firsts for t in tower_checks[(name, shell, f)]]
            runs[name][shell]["start_towers"] = tower_summary(info)
    pooled = {}
    for shell in SHELLS:
        cases = [c for name, *_ in settings for c in all_cases[(name, shell)]]
        pooled[shell] = summarise(cases, sum(len(tower_lists[n]) for n, *_ in settings),
                                  sum(d for *_, d in settings))
        info = [t for (n, s, f), ts in sorted(tower_checks.items()) if s == shell for t in ts]
        pooled[shell]["start_towers"] = tower_summary(info)
        pooled[shell]["start_towers"].pop("pymunk_falls_towers")
        per = [runs[name][shell]["per_draw"] for name, *_ in settings]
        pooled[shell]["per_draw"] = {"cases": sum(r["cases"] for r in per),
                                     "agree": sum(r["agree"] for r in per)}
        pooled[shell]["per_draw"]["share"] = (pooled[shell]["per_draw"]["agree"]
                                              / pooled[shell]["per_draw"]["cases"])
    wall = time.time() - started
    results = {
        "experiment": "E12 model vs physics",
        "command": "python experiments/e12_model_vs_physics.py" + (" --quick" if args.quick
                                                                  else ""),
        "seed": args.seed, "walk": WALK, "coin_mass": 0.01, "shell_masses": SHELLS,
        "quick": args.quick, "wall_seconds": round(wall, 1),
        "settings": {n: {"params": par, "boxes": b, "draws": d} for n, par, b, d in settings},
        "rules": "mass/order/edge; model = " + MODEL_RULE,
        "runs": runs, "pooled": pooled,
    }

    # examples of each class (first in measurement order), for the findings
    examples = {}
    for (name, shell), cases in all_cases.items():
        task, model = _MODELS[(name, shell)]
        for c in cases:
            cls = c["class"]
            if cls is None or (shell, cls) in examples:
                continue
            s = tower_lists[name][c["tower"]]
            examples[(shell, cls)] = {
                "setting": name, "shell_mass": shell, "class": cls,
                "state": model.describe_state(s), "action": model.describe_action(c["action"]),
                "model": c["model"], "world": c["world"], "preds": c["preds"]}
    results["examples"] = list(examples.values())

    if args.cases:
        with open(args.cases, "w") as f:
            for (name, shell), cases in all_cases.items():
                _, model = _MODELS[(name, shell)]
                for c in cases:
                    f.write(json.dumps({"setting": name, "shell_mass": shell,
                                        "state": model.describe_state(
                                            tower_lists[name][c["tower"]]),
                                        "action_name": model.describe_action(c["action"]),
                                        **c}) + "\n")

    drawn = []
    if (not args.quick or args.pictures) and not args.no_pictures:
        counts = Counter()
        for name, shell, how, which in PICTURES:
            cases = all_cases.get((name, shell), [])
            wrong = [c for c in cases if not c["agrees"]]
            if how == "worst":
                pick = sorted(wrong, key=lambda c: -c["distance"])[which - 1:which]
            else:
                pick = [c for c in wrong if c["class"] == which][:1]
            if not pick:
                continue
            c = pick[0]
            _, model = _MODELS[(name, shell)]
            if how == "worst":
                counts[(name, shell)] += 1
                path = out / f"e12_worst_{name}_shell{shell}_{counts[(name, shell)]}.png"
            else:
                slug = "".join(ch if ch.isalnum() else "_" for ch in which).strip("_")
                path = out / f"e12_class_{slug.replace('__', '_')}_{name}_shell{shell}.png"
            caption = (f"{name}, shell {shell} kg: {model.describe_action(c['action'])}: "
                       f"model fallen={c['model']}, pymunk fallen={c['world']} "
                       f"[class: {c['class']}]")
            picture(name, shell, tower_lists[name][c["tower"]], c["action"], args.seed,
                    path, caption)
            drawn.append({"file": path.name, "setting": name, "shell_mass": shell,
                          "pick": f"{how} {which}", "class": c["class"],
                          "state": model.describe_state(tower_lists[name][c["tower"]]),
                          "action": model.describe_action(c["action"]),
                          "model": c["model"], "world": c["world"]})
    results["pictures"] = drawn
    results["wall_seconds"] = round(time.time() - started, 1)

    (out / "e12.json").write_text(json.dumps(results, indent=1) + "\n")
    (out / "e12_table.md").write_text(
        "# E12: model vs physics\n\n"
        f"`{results['command']}` (seed {args.seed}; {results['wall_seconds']:.0f} s wall). "
        "Towers: distinct reachable states; placements: every legal `place` in each. "
        "Agreement: same `fallen=k` and the same observable next state. Model pessimistic: "
        "the model says more boxes fall than pymunk; optimistic: fewer. The interval "
        "treats placements as independent, which those of one tower are not.\n\n"
        + table(results, settings)
        + "\n## Per draw, and 'does anything fall?'\n\n"
        "Per draw: every drawn state counted as often as it was drawn (`ipu agreement` "
        "counts each distinct state once, as the table above). 'Anything falls?': the model "
        "and pymunk agree "
        "on whether fallen = 0.\n\n" + yes_no_table(results, settings)
        + "\n## Disagreements by class (all settings)\n\n"
        "The smallest change to the model's rule that reproduces pymunk's count (see the "
        "script's docstring); `a or b`: either change alone does; `a + b`: both are "
        "needed.\n\n"
        + class_table(results)
        + "\n## How often each static rule predicts pymunk's count (all settings, % of "
        "placements)\n\n" + rule_table(results))
    print(table(results, settings))
    print(class_table(results))
    print(rule_table(results))
    print(f"wall {results['wall_seconds']} s; wrote {out}/e12.json, e12_table.md and "
          f"{len(drawn)} pictures", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
