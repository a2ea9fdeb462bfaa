"""Fixtures the agents' tests share."""

import pytest

from ggp_agents.evaluation import backends, batched, serial


@pytest.fixture(autouse=True)
def one_spare_cpu(monkeypatch):
    """``auto`` sees one spare CPU in every test, so it picks a single-process backend whatever the
    machine's load (every backend gives the same results; tests of the rule set their own)."""
    monkeypatch.setattr(backends, "spare_cpus", lambda: 1)


@pytest.fixture
def interrupt_generation(monkeypatch):
    """``interrupt_generation(n, pop_size)``: the n-th generation's ``evaluate`` call (1-based) on the
    serial or batched backend raises KeyboardInterrupt, like a Ctrl-C. Calls for fewer networks than the
    population are the champion's validation and confirmation episodes, not a generation.
    ``monkeypatch.undo()`` disarms it."""

    def arm(n: int, pop_size: int) -> None:
        calls = {"n": 0}
        for cls in (serial.SerialBackend, batched.BatchedBackend):
            real = cls.evaluate

            def evaluate(self, networks, seeds, *args, real=real, **kw):
                if len(networks) == pop_size:
                    calls["n"] += 1
                    if calls["n"] == n:
                        raise KeyboardInterrupt
                return real(self, networks, seeds, *args, **kw)

            monkeypatch.setattr(cls, "evaluate", evaluate)

    return arm
