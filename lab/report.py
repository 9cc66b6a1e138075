"""The results of experiments for people: per setting the mean of each metric over
the policies with its 95% interval, the exact optimum where it was computed, each of
the thesis' claims checked (reproduced, or differs and where), one plot per figure,
and every raw number in a JSON file. Everything is written atomically."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

from ipu.runtime.documents import atomic_write_bytes

from .spec import Check, Experiment, Plot, Setting, matches, param_text, shown

# Student's t, 97.5% quantile, by degrees of freedom (for the interval over policies).
T975 = {1: 12.706, 2: 4.303, 3: 3.182, 4: 2.776, 5: 2.571, 6: 2.447, 7: 2.365, 8: 2.306,
        9: 2.262, 10: 2.228, 12: 2.179, 15: 2.131, 20: 2.086, 30: 2.042}
SHOWN = {"actions": ("actions", 2), "success": ("success", 3), "reward": ("reward", 2),
         "iterations": ("iterations", 1), "plan_s": ("plan s", 2),
         "questions": ("questions", 2), "constraint_rate": ("constraints kept", 3),
         "value": ("value", 2), "physics_success": ("pymunk success", 3),
         "physics_constraint_rate": ("pymunk constraints kept", 3),
         "surprises": ("surprises", 2), "replans": ("replans", 2),
         "agreement": ("model = pymunk", 3), "placements": ("actions compared", 0),
         "constraint_drops": ("constraint value falls", 2)}


def t975(df: int) -> float:
    if df <= 0:
        return float("nan")
    known = [d for d in sorted(T975) if d <= df]
    return T975[known[-1]] if df <= 30 else 1.96


@dataclass
class Summary:
    """A setting's metrics over its policies: mean and half-width of the 95% interval."""

    setting: Setting
    n: int
    means: dict = field(default_factory=dict)
    halves: dict = field(default_factory=dict)
    exact: float | None = None
    exact_note: str = ""
    history: list = field(default_factory=list)    # per policy, [(it, value, cvalue)]
    trials: int = 0                                 # per policy, in the pymunk world


def summarize(experiment: Experiment, quick: bool, results: dict, jobs) -> list[Summary]:
    by_setting: dict = {}
    exact: dict = {}
    for job in jobs:
        result = results[job.key]
        if job.solver == "exact":
            exact[job.params] = result
            continue
        by_setting.setdefault((job.params, job.solver, job.objective), []).append(result)
    out = []
    for setting in experiment.settings(quick):
        rows = by_setting.get((experiment.base_params + setting.params, setting.solver,
                               setting.objective), [])
        s = Summary(setting, len(rows))
        rows = [_with_drops(r) for r in rows]
        for metric in SHOWN:
            values = [r[_field(metric)] for r in rows if _field(metric) in r
                      and r[_field(metric)] is not None and not _nan(r[_field(metric)])]
            if values:
                mean = sum(values) / len(values)
                sd = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1)) \
                    if len(values) > 1 else 0.0
                s.means[metric] = mean
                s.halves[metric] = t975(len(values) - 1) * sd / math.sqrt(len(values)) \
                    if len(values) > 1 else float("nan")
        s.history = [r["history"] for r in rows if "history" in r]
        s.trials = max((r.get("trials", 0) for r in rows), default=0)
        found = exact.get(experiment.base_params + setting.params)
        if found is not None:
            s.exact = found.get("value")
            s.exact_note = found.get("refused", "")
        out.append(s)
    return out


def _with_drops(result: dict) -> dict:
    """A result with the iterations after which the constraint value fell (from its
    per-iteration history, where it has one): the thesis' alternation shows there."""
    history = result.get("history")
    if not history:
        return result
    drops = sum(1 for a, b in zip(history, history[1:]) if b[2] < a[2] - 1e-9)
    return result | {"constraint_drops": drops}


def _field(metric: str) -> str:
    return "reward" if metric == "value" else metric


def _nan(v) -> bool:
    return isinstance(v, float) and math.isnan(v)


# ---------------------------------------------------------------- the claims


@dataclass
class Verdict:
    check: Check
    holds: bool | None
    why: str


def judge(check: Check, summaries: list[Summary]) -> Verdict:
    rows = [s for s in summaries if _selected(check, s)]
    rows = [s for s in rows if check.metric in s.means]
    if not rows:
        return Verdict(check, None, "no setting has this metric")
    label = SHOWN[check.metric][0]
    bad, compared = [], 0                     # nothing compared decides nothing
    for s in rows:
        m = s.means[check.metric]
        compared += check.at_most is not None or check.at_least is not None
        if check.at_most is not None and m > check.at_most:
            bad.append(f"{s.setting.label}: {label} {m:.3g} > {check.at_most:g}")
        if check.at_least is not None and m < check.at_least:
            bad.append(f"{s.setting.label}: {label} {m:.3g} < {check.at_least:g}")
    if check.increasing is not None:
        for a, b in _along_grid(rows):
            compared += 1
            ma, mb = a.means[check.metric], b.means[check.metric]
            if (check.increasing and mb < ma - _slack(a, b, check.metric)) or \
                    (not check.increasing and mb > ma + _slack(a, b, check.metric)):
                bad.append(f"{label} {ma:.3g} at {a.setting.label}, {mb:.3g} at "
                           f"{b.setting.label}")
    if check.linear is not None:
        compared += len(rows)
        bad += _linear(check, rows, label)
    if check.grows is not None:
        found, pairs = _grows(check, summaries, label)
        compared += pairs
        bad += found
    if check.below_solver:
        other = {s.setting.params: s for s in summaries
                 if s.setting.solver == check.below_solver and check.metric in s.means}
        for s in rows:
            o = other.get(s.setting.params)
            compared += o is not None
            if o is not None and s.means[check.metric] >= o.means[check.metric]:
                bad.append(f"{s.setting.label}: {label} {s.means[check.metric]:.3g}, "
                           f"{check.below_solver} {o.means[check.metric]:.3g}")
    if bad:
        return Verdict(check, False, "; ".join(bad[:3]) + (" …" if len(bad) > 3 else ""))
    if not compared:
        return Verdict(check, None, "nothing to compare in these settings")
    return Verdict(check, True, f"holds in all {len(rows)} settings")


def _linear(check: Check, rows, label) -> list[str]:
    rule, bad = check.linear, []
    for s in rows:
        value = _number(dict(s.setting.params).get(rule.param, ""))
        if not isinstance(value, float):
            bad.append(f"{s.setting.label}: {rule.param} is not a number here")
            continue
        bound = rule.scale * value + rule.offset
        m = s.means[check.metric]
        slack = 0.0 if math.isnan(s.halves.get(check.metric, 0.0)) else s.halves[check.metric]
        wrong = {"at_most": m > bound + slack, "at_least": m < bound - slack,
                 "equals": abs(m - bound) > max(slack, 1e-9)}[rule.relation]
        if wrong:
            bad.append(f"{s.setting.label}: {label} {m:.3g}, bound {bound:g}")
    return bad


def _grows(check: Check, summaries, label) -> tuple[list[str], int]:
    """(what breaks the rule, how many pairs were compared)."""
    rule, bad, compared = check.grows, [], 0
    low, high = param_text(rule.low), param_text(rule.high)
    pairs: dict = {}
    for s in summaries:
        if not _selected(check, s) or check.metric not in s.means:
            continue
        given = dict(s.setting.params)
        rest = (tuple((k, v) for k, v in s.setting.params if k != rule.param),
                s.setting.solver, s.setting.objective)
        if given.get(rule.param) in (low, high):
            pairs.setdefault(rest, {})[given[rule.param]] = s
    for pair in pairs.values():
        if low in pair and high in pair:
            compared += 1
            a, b = pair[low], pair[high]
            if b.means[check.metric] < a.means[check.metric] - _slack(a, b, check.metric):
                bad.append(f"{label} {a.means[check.metric]:.3g} at {a.setting.label}, "
                           f"{b.means[check.metric]:.3g} at {b.setting.label}")
    return bad, compared


def _selected(check: Check, s: Summary) -> bool:
    if check.solver and s.setting.solver != check.solver:
        return False
    if check.objective and (s.setting.solver != "cpgi" or
                            s.setting.objective != check.objective):
        return False
    return matches(s.setting.params, check.where)


def _along_grid(rows: list[Summary]):
    """Neighbours along the first grid parameter, the others (and solver) fixed."""
    groups: dict = {}
    for s in rows:
        rest = (s.setting.params[1:], s.setting.solver, s.setting.objective)
        groups.setdefault(rest, []).append(s)
    for members in groups.values():
        members.sort(key=lambda s: _number(s.setting.params[0][1]) if s.setting.params else 0)
        yield from zip(members, members[1:])


def _slack(a: Summary, b: Summary, metric: str) -> float:
    """Differences inside the intervals are no trend."""
    ha, hb = a.halves.get(metric, 0.0), b.halves.get(metric, 0.0)
    return (0.0 if math.isnan(ha) else ha) + (0.0 if math.isnan(hb) else hb)


def _number(text: str):
    try:
        return float(text)
    except ValueError:
        return text


# ---------------------------------------------------------------- output


def experiment_markdown(experiment: Experiment, summaries: list[Summary], verdicts,
                        plots: list[str]) -> str:
    spec = experiment.spec
    lines = [f"## {spec.id}: {spec.title}", ""]
    if spec.thesis or spec.claim:
        lines += [f"**Thesis** ({spec.thesis}): {' '.join(spec.claim.split())}", ""]
    metrics = [m for m in SHOWN if any(m in s.means for s in summaries) and m != "value"]
    if not spec.prefs and not any(s.setting.prefs for s in summaries):   # nothing to keep
        metrics = [m for m in metrics if m not in ("constraint_rate", "physics_constraint_rate")]
    metrics = [m for m in metrics if m != "questions" or
               any(s.means.get("questions") for s in summaries)]
    grid = [k for k, _ in summaries[0].setting.params] if summaries else []
    has_exact = any(s.exact is not None or s.exact_note for s in summaries)
    head = grid + ["solver", "policies"] + [SHOWN[m][0] for m in metrics] + \
        (["exact optimum"] if has_exact else [])
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for s in summaries:
        who = s.setting.solver if s.setting.solver != "cpgi" else \
            f"cpgi ({s.setting.objective})"
        cells = [shown(k, v) for k, v in s.setting.params] + [who, str(s.n)]
        cells += [_mean(s, m) for m in metrics]
        if has_exact:
            cells.append(f"{s.exact:.2f}" if s.exact is not None else
                         ("refused" if s.exact_note else ""))
        lines.append("| " + " | ".join(cells) + " |")
    lines.append("")
    lines.append("Means over the policies of a setting, ± the half-width of their 95% "
                 "interval (Student's t); reward is the mean discounted reward of the "
                 "simulated episodes.")
    if "agreement" in metrics:
        lines[-1] += (" model = pymunk is the share of actions (each legal one in every "
                      "distinct state that random legal walks reach, per draw) whose "
                      "observation and observable next state the task's pymunk world "
                      "reproduces, as `ipu agreement` measures it.")
    if "physics_success" in metrics:
        trials = max(s.trials for s in summaries)
        lines[-1] += (f" The pymunk columns are shares of {trials} trials per "
                      "policy in the task's physical world (pymunk), each with its own coins "
                      "drawn from the prior and a truthful user; surprises and replans are "
                      "per trial.")
    if verdicts:
        lines += ["", "| the thesis says | we measured | verdict |", "|---|---|---|"]
        for v in verdicts:
            word = {True: "reproduced", False: "differs", None: "undecided"}[v.holds]
            lines.append(f"| {v.check.says or v.check.metric} | {v.why} | {word} |")
    if spec.notes:
        lines += ["", " ".join(spec.notes.split())]
    for name in plots:
        lines += ["", f"![{spec.id}]({name})"]
    return "\n".join(lines) + "\n"


def _mean(s: Summary, metric: str) -> str:
    if metric not in s.means:
        return ""
    digits = SHOWN[metric][1]
    half = s.halves.get(metric, float("nan"))
    text = f"{s.means[metric]:.{digits}f}"
    return text if math.isnan(half) else f"{text} ± {half:.{digits}f}"


def draw(plot: Plot, experiment: Experiment, summaries: list[Summary], folder: Path) -> str:
    """One PNG (headless matplotlib); returns its file name."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(6.4, 4.0), dpi=110)
    if plot.kind == "history":
        _history(ax, plot, summaries)
    else:
        _metric(ax, plot, summaries)
    ax.set_title(plot.title or f"{experiment.id}: {experiment.spec.title}", fontsize=10)
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    fig.tight_layout()
    path = folder / plot.file
    import io
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buffer.getvalue())
    return plot.file


def _history(ax, plot: Plot, summaries: list[Summary]) -> None:
    """The first policy's value (or constraint value) after each iteration."""
    column = 2 if plot.y == "constraint_value" else 1
    for s in summaries:
        if not s.history or not matches(s.setting.params, plot.where):
            continue
        steps = s.history[0]
        ax.plot([h[0] for h in steps], [h[column] for h in steps], marker=".",
                label=s.setting.label)
    ax.set_xlabel("iteration")
    ax.set_ylabel("constraint value" if column == 2 else "value")


def _metric(ax, plot: Plot, summaries: list[Summary]) -> None:
    series: dict = {}
    for s in summaries:
        if plot.y not in s.means or plot.x not in dict(s.setting.params):
            continue
        name = _series_name(plot, s)
        series.setdefault(name, []).append(s)
    for name, rows in series.items():
        rows.sort(key=lambda s: _number(dict(s.setting.params)[plot.x]))
        xs = [_number(shown(plot.x, dict(s.setting.params)[plot.x])) for s in rows]
        ys = [s.means[plot.y] for s in rows]
        err = [0.0 if math.isnan(s.halves.get(plot.y, 0.0)) else s.halves[plot.y] for s in rows]
        ax.errorbar(xs, ys, yerr=err, marker="o", capsize=3, label=name)
    if plot.exact:
        rows = sorted({s.setting.params: s for s in summaries if s.exact is not None}.values(),
                      key=lambda s: _number(dict(s.setting.params)[plot.x]))
        if rows:
            ax.plot([_number(dict(s.setting.params)[plot.x]) for s in rows],
                    [s.exact for s in rows], "k--", label="exact optimum")
    ax.set_xlabel(plot.x)
    ax.set_ylabel(SHOWN[plot.y][0])
    if plot.log_y:
        ax.set_yscale("log")


def _series_name(plot: Plot, s: Summary) -> str:
    if plot.series == "solver":
        return s.setting.solver if s.setting.solver != "cpgi" else \
            f"cpgi ({s.setting.objective})"
    return f"{plot.series}={shown(plot.series, dict(s.setting.params).get(plot.series, '?'))}"


def write_json(path: Path, doc: dict) -> None:
    atomic_write_bytes(path, (json.dumps(doc, indent=1, sort_keys=True, default=str) + "\n")
                       .encode())
