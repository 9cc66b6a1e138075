"""ipu — interactive planning under uncertainty.

    import ipu
    task = ipu.load("tasks/box_stacking.yaml", boxes=4)   # checked and compiled
    plan = ipu.plan(task)                                  # auto: the best solver that fits
    print(plan.solver, plan.reason, plan.value)
    stats = ipu.simulate(plan, episodes=1000, seed=1)
    plan.save("p.json"); again = ipu.Plan.load("p.json")
    ipu.check_properties(task).ok; ipu.agreement(task, states=20).share

Experiment files run through ``ipu.lab.experiment``: the lab is a front end of its own
beside this API, on the same application layer.

The top-level folders of the repository form one namespace: ``dsl/`` is ``ipu.dsl``,
``compiler/`` is ``ipu.compiler``, ``runtime/`` is ``ipu.runtime``, ``hardware/`` is
``ipu.hardware``, ``app/`` is ``ipu.app`` and ``cli/`` is ``ipu.cli``. See
docs/api.md.
"""

__version__ = "0.1.0"

__all__ = ["Plan", "SolverRefused", "Task", "TaskError", "TaskErrors", "agreement",
           "check_properties", "load", "plan", "run", "simulate", "solvers"]

_API = {"Task", "agreement", "check_properties", "load", "plan", "run", "simulate", "solvers"}


def __getattr__(name):
    # loaded on first use: `import ipu` stays light (numba loads with the first task)
    if name in _API:
        from . import api
        return getattr(api, name)
    if name == "Plan":
        from ipu.app.planning import Plan
        return Plan
    if name in ("TaskError", "TaskErrors"):
        from ipu.dsl import errors
        return getattr(errors, name)
    if name == "SolverRefused":
        from ipu.runtime.solvers import SolverRefused
        return SolverRefused
    raise AttributeError(f"module 'ipu' has no attribute {name!r}")
