"""ipu.lab: experiment files run into reports (``ipu experiments``), and the benchmark
suite of ``ipu bench``.

    from ipu.lab import experiment
    run = experiment("experiments/e3_foundation.yaml", out="results", quick=True)
    run.verdicts()           # experiment id -> its claims as judged
"""

__all__ = ["ExperimentsRun", "experiment"]


def __getattr__(name):
    # loaded on first use: importing ipu.lab's modules stays light
    if name in __all__:
        from . import experiments
        return getattr(experiments, name)
    raise AttributeError(f"module 'ipu.lab' has no attribute {name!r}")
