"""A test env that fails on demand, for the backends' retry and crash handling.

It lives in a module of its own, registered on import, so that worker processes and Ray actors
can build it by the id ``"flaky_env:ggptest/Flaky-v0"`` once this directory is on their
``sys.path`` (process workers get the test process's ``sys.path``; the Ray fixture passes it
in ``code_search_path``).
"""

from __future__ import annotations

import os
import time

import gymnasium as gym
import numpy as np
from gymnasium import spaces

ENV_ID = "ggptest/Flaky-v0"
#: What the backends are given: the module to import, then the id.
TASK_ID = f"flaky_env:{ENV_ID}"
#: The action that triggers the failure.
POISON = 2


def _first_to_create(path: str) -> bool:
    """Create ``path``; True for the one caller that made it (atomic across processes), False if it existed."""
    try:
        os.close(os.open(path, os.O_CREAT | os.O_EXCL | os.O_WRONLY))
    except FileExistsError:
        return False
    return True


class FlakyEnv(gym.Env):
    """Five steps of a noisy signal; action 2 fails in the way ``failure`` says.

    Observation: ``Box(0, 1, (1,))``, a fresh uniform draw every step. Actions: ``Discrete(3)``.
    Reward: ``obs * (action + 1)``. Episode end: after ``length`` steps.

    Arguments:
        failure: ``"none"``, ``"raise"`` (``step`` raises RuntimeError) or ``"exit"``
            (``os._exit(3)``: the process dies without a word) or ``"hang"`` (``step`` never
            returns) when action 2 is taken;
            ``"exit_on_make"``: the process dies as the env is made.
        once: a file path; if given, the failure happens only while that file does not exist,
            and the file is created just before failing, so a retry succeeds. Creating it is atomic
            (``O_EXCL``), so of two workers taking the action at once only one fails.
        length: steps per episode.
        delay, slow_seeds: every step of an episode reset with a seed in ``slow_seeds`` sleeps
            ``delay`` seconds (a slow env: a lower bound on an evaluation's time).
        make_delay: seconds the env takes to be made (a worker slow to start).
    """

    def __init__(self, failure: str = "none", once: str | None = None, length: int = 5, delay: float = 0.0, slow_seeds=(), make_delay: float = 0.0):
        if failure not in ("none", "raise", "exit", "hang", "exit_on_make"):
            raise ValueError(f"invalid failure={failure!r}: expected 'none', 'raise', 'exit', 'hang' or 'exit_on_make'")
        if failure == "exit_on_make":
            os._exit(4)
        time.sleep(make_delay)
        self.failure, self.once, self.length = failure, once, length
        self.delay, self.slow_seeds, self._slow = float(delay), {int(s) for s in slow_seeds}, False
        self.observation_space = spaces.Box(0.0, 1.0, (1,), dtype=np.float64)
        self.action_space = spaces.Discrete(3)
        self._t = 0
        self._obs = np.zeros(1)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self._slow = seed in self.slow_seeds
        self._t = 0
        self._obs = self.np_random.uniform(0.0, 1.0, 1)
        return self._obs.copy(), {}

    def step(self, action):
        action = int(action)
        if action == POISON and self.failure in ("raise", "exit", "hang"):
            if self.once is None or _first_to_create(self.once):
                if self.failure == "raise":
                    raise RuntimeError("flaky env: poisoned action")
                if self.failure == "hang":
                    while True:
                        time.sleep(60)
                os._exit(3)
        if self._slow:
            time.sleep(self.delay)
        reward = float(self._obs[0]) * (action + 1)
        self._t += 1
        self._obs = self.np_random.uniform(0.0, 1.0, 1)
        return self._obs.copy(), reward, False, self._t >= self.length, {}


if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point="flaky_env:FlakyEnv")
