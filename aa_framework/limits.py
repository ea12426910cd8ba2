"""Upper bounds of the numbers a config or a command may hold (checked before a run starts).

A module of constants (and the whole-seconds rounding engines apply to a time limit) only,
so that a command that checks one (``aa plan --time-limit``) does not import the config's
pydantic models."""

import math

MAX_TIME_LIMIT = 86_400.0  # seconds per planner call: a day
MAX_HORIZON = 100  # anticipated tasks (the paper: up to 6)
MAX_DAYS = 365  # earlier days of history (each one is a routine in every prompt)
MAX_ACTIVITIES = 1_000  # activities a day interleaves (the domain's library bounds it further)
MAX_REPLANS = 1_000
MAX_WORKERS = 1_024
MAX_REPETITIONS = 100_000
MAX_TRIALS = 100_000  # repetitions x sweep cells
MAX_UTILITY = 1e9  # soft-goal utility; planners add these up in integers


def limit_seconds(time_limit: float) -> int:
    """A whole number of seconds for engines that take one (at least 1)."""
    return max(1, math.ceil(time_limit))
