"""Simulating a policy in its task's own model, whatever made it: a graph is run
through the compiled episodes pass, a baseline applies its rule at every step, and an
online policy searches at every step."""

from __future__ import annotations


def simulate_policy(model, doc: dict, graph, episodes: int, seed: int,
                    time_per_step: float | None = None,
                    trials_per_step: int | None = None):
    """Statistics (runtime.simulate.Stats, or OnlineStats for an online policy) of
    ``episodes`` episodes of the policy ``doc`` describes. SettingsError when an
    online budget cannot work."""
    from ipu.runtime.baselines import simulate_greedy, simulate_random
    from ipu.runtime.simulate import simulate_graph
    solver = doc["solver"]["name"]
    if solver == "random":
        return simulate_random(model, episodes, seed, max_steps=model.horizon or 100_000)
    if solver == "greedy":
        return simulate_greedy(model, episodes, seed,
                               particles=int(doc["solver"]["settings"]["particles"]))
    if solver == "online":
        from ipu.runtime.online import settings_of, simulate_online
        settings = settings_of(doc, time_per_step=time_per_step,
                               trials_per_step=trials_per_step)
        return simulate_online(model, settings, episodes, seed)
    return simulate_graph(model, graph, episodes, seed)


def policy_of(model, doc: dict, graph, seed: int, time_per_step: float | None = None,
              trials_per_step: int | None = None):
    """What a trial follows: the graph, or an online policy's search (a controller of
    runtime.execute). ValueError for a baseline, which has nothing to follow."""
    solver = doc["solver"]["name"]
    if solver in ("random", "greedy"):
        raise ValueError(f"the {solver} baseline has no graph to run",
                         "ipu simulate runs baselines; plan with another solver to run")
    if solver != "online":
        return graph
    from ipu.runtime.online import OnlineController, settings_of
    settings = settings_of(doc, time_per_step=time_per_step, trials_per_step=trials_per_step)
    return OnlineController(model, settings, seed)
