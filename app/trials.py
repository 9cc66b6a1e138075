"""What a trial comes to: the summary `ipu run` prints and the web app shows."""

from __future__ import annotations


def trial_summary(model, trial, world: str, log=None, knowledge=None, render=None) -> dict:
    """The trial's outcome, counts and the files it wrote (their paths as given)."""
    from ipu.compiler.layout import STATUS_NAMES
    totals = observation_totals(model, trial.steps)
    status = "stopped" if trial.stopped else STATUS_NAMES[trial.status]
    return {"success": trial.success, "actions": trial.actions,
            "questions": trial.questions, "fallen": totals.get("fallen"),
            "discounted_reward": round(trial.discounted_reward, 9),
            "unanswered": trial.unanswered, "replans": trial.replans,
            "surprises": trial.surprises,
            "status": status, "stopped": trial.stopped, "world": world,
            "log": log, "knowledge": knowledge, "render": render,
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
