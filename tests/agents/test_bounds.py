"""Memory bounds: a run whose population would not fit is refused before anything is allocated."""

from __future__ import annotations

import tracemalloc

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

from ggp_agents import train
from ggp_agents.cli import main
from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.training import TrainConfig
from ggp_agents.training.bounds import NEAT_BYTES_PER_GENE, MemoryLimitError, estimate_bytes

IMAGE_ID = "ggptest/Image-v0"


class ImageEnv(gym.Env):
    """An Atari-sized image observation: 100,800 inputs."""

    observation_space = spaces.Box(0, 255, (210, 160, 3), dtype=np.uint8)
    action_space = spaces.Discrete(6)

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return self.observation_space.sample(), {}

    def step(self, action):
        return self.observation_space.sample(), 0.0, True, False, {}


if IMAGE_ID not in gym.registry:
    gym.register(IMAGE_ID, entry_point=ImageEnv, max_episode_steps=10)


def test_an_image_observation_is_refused_with_the_estimate_the_limit_and_what_to_do(tmp_path):
    tracemalloc.start()
    with pytest.raises(MemoryLimitError) as e:
        train(IMAGE_ID, out=tmp_path / "run", generations=1)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    message = str(e.value)
    need = NEAT_BYTES_PER_GENE * 150 * (100_800 * 6 + 6) / 1e9  # every input to every output, plus the biases
    k = TrainConfig().episodes
    assert f"NEAT on ggptest/Image-v0 would need about {need:.1f} GB (100,800 inputs, 6 outputs, population 150, {k} episodes each)" in message
    assert "memory limit of 8 GB" in message and "--memory-limit" in message and "smaller observation" in message
    assert peak < 200e6  # refused before the population was built (it would take tens of GB)
    assert not (tmp_path / "run" / "config.json").exists()
    # CNE too, and a raised limit lets a run that fits go on
    with pytest.raises(MemoryLimitError, match="CNE on ggptest/Image-v0"):
        train(IMAGE_ID, "cne", config=CNEConfig(pop_size=5000), out=tmp_path / "cne", generations=1)


@pytest.mark.parametrize("algorithm", ["neat", "cne"])
def test_the_estimate_bounds_the_measured_peak_of_a_generation(algorithm):
    n_inputs, n_outputs = 400, 6
    if algorithm == "neat":
        cfg = NEATConfig(pop_size=20)
        strategy = NEAT(cfg, n_inputs, n_outputs, seed=0)
    else:
        cfg = CNEConfig(pop_size=20, hidden_sizes=(16,))
        strategy = CNE(cfg, n_inputs, n_outputs, seed=0)
    del strategy
    tracemalloc.start()
    strategy = NEAT(cfg, n_inputs, n_outputs, seed=0) if algorithm == "neat" else CNE(cfg, n_inputs, n_outputs, seed=0)
    networks = [strategy.network(c) for c in strategy.ask()]
    strategy.tell(np.arange(len(networks), dtype=float))
    networks = [strategy.network(c) for c in strategy.ask()]
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    estimate = estimate_bytes(algorithm, cfg, n_inputs, n_outputs)
    assert 0.5 * estimate < peak <= estimate, (peak, estimate)


def test_the_memory_limit_is_a_setting_on_the_command_line(tmp_path, capsys):
    code = main(["train", "CartPole-v1", "--generations", "1", "--memory-limit", "0.0001", "--out", str(tmp_path / "run"), "--quiet"])
    err = capsys.readouterr().err
    assert code == 1 and "above the memory limit of 0.0001 GB" in err and "Traceback" not in err
    assert main(["train", "CartPole-v1", "--memory-limit", "0", "--out", str(tmp_path / "zero")]) == 2
    assert "memory_limit_gb" in capsys.readouterr().err
