"""Time budgets, as the planners check them."""

from __future__ import annotations

import time


def out_of_time(time_limit: float | None, start: float) -> bool:
    """Whether the time limit has passed (checked between iterations: the iteration
    under way when it passes is finished, and the best graph so far returned)."""
    return time_limit is not None and time.perf_counter() - start >= time_limit
