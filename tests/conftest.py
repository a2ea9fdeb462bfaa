import os

# No display and no sound card in CI: pygame draws off-screen.
os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")


import importlib.util  # noqa: E402

import pytest  # noqa: E402

from ggp_envs import compiled  # noqa: E402


@pytest.fixture(params=["compiled", "numpy"])
def kernels(request, monkeypatch):
    """Run a test with the compiled kernels (ggp_envs.compiled; skipped without numba) and with the numpy code.
    Objects read the switch when they are made, so make them inside the test."""
    if request.param == "compiled" and importlib.util.find_spec("numba") is None:
        pytest.skip("numba is not installed")
    monkeypatch.setattr(compiled, "ENABLED", request.param == "compiled")
    return request.param
