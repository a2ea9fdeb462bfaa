"""Train by env id: acceptance runs, the run directory, determinism, resume, stops and bad input.

Every run has a fixed seed and a small budget. Mechanics tests use a short CartPole
(``max_episode_steps`` passed through the env kwargs) so a generation takes milliseconds.
Only the serial backend is used here.
"""

import json
import math
import os
import sys
import textwrap

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from small_runs import read_log, untimed  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

import ggp_agents.evaluation.serial as evaluation
import ggp_envs  # registers the ggp/ ids
from ggp_agents import load_champion, resume, train
from ggp_agents.cne import CNEConfig
from ggp_agents.envs import make_env
from ggp_agents.evaluation import FitnessKeyError, SerialBackend, evaluate_candidate
from ggp_agents.neat import NEATConfig
from ggp_agents.spaces import SpaceAdapter
from ggp_agents.training import generation_seeds, heldout_seeds

#: the per-generation log columns the trainer documents
LOG_KEYS = {
    "generation", "best", "mean", "std", "min", "best_so_far", "champion_fitness", "champion_validation", "champion_confirmation",
    "threshold_confirmed", "species", "compatibility_threshold", "hidden_nodes_mean", "connections_mean", "evaluations", "env_steps",
    "evals_per_s", "steps_per_s", "seconds", "elapsed",
}
#: a quick CartPole: episodes of at most 60 steps, so the 475 threshold is never reached
SHORT_CARTPOLE = {"max_episode_steps": 60}
FAST = dict(env_kwargs=SHORT_CARTPOLE, pop_size=20, episodes=2, heldout_episodes=5)


def champion_data(run_dir):
    return json.loads((run_dir / "champion.json").read_text(encoding="utf-8"))


def summary_untimed(run_dir):
    data = json.loads((run_dir / "summary.json").read_text(encoding="utf-8"))
    data.pop("elapsed")
    return data


# ------------------------------------------------------------ a third-party env
class DictTargetEnv(gym.Env):
    """Walk a point to the corner the goal names; observation ``{"pos": Box(2), "goal": Discrete(4)}``.

    Actions: 0 stay, 1 right, 2 left, 3 up, 4 down (0.1 per step). Reward: minus the distance to
    the goal corner, each step; 20 steps per episode. A player must read both parts of the Dict.
    """

    CORNERS = np.array([[-0.8, -0.8], [-0.8, 0.8], [0.8, -0.8], [0.8, 0.8]])
    MOVES = np.array([[0.0, 0.0], [0.1, 0.0], [-0.1, 0.0], [0.0, 0.1], [0.0, -0.1]])

    def __init__(self, steps: int = 20):
        self.observation_space = spaces.Dict(
            {"pos": spaces.Box(-1.0, 1.0, (2,), dtype=np.float64), "goal": spaces.Discrete(4)}
        )
        self.action_space = spaces.Discrete(5)
        self.steps = steps

    def _obs(self):
        return {"pos": self.pos.copy(), "goal": self.goal}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.pos = self.np_random.uniform(-0.5, 0.5, 2)
        self.goal = int(self.np_random.integers(4))
        self.t = 0
        return self._obs(), {}

    def step(self, action):
        self.pos = np.clip(self.pos + self.MOVES[int(action)], -1.0, 1.0)
        self.t += 1
        distance = float(np.linalg.norm(self.pos - self.CORNERS[self.goal]))
        return self._obs(), -distance, False, self.t >= self.steps, {"distance": distance}


DICT_ID = "ggptest/DictTarget-v0"  # no reward_threshold
DICT_THRESHOLD_ID = "ggptest/DictTargetThreshold-v0"  # reward_threshold -12
for _id, _threshold in ((DICT_ID, None), (DICT_THRESHOLD_ID, -12.0)):
    if _id not in gym.registry:
        gym.register(_id, entry_point=DictTargetEnv, reward_threshold=_threshold)
#: CartPole cut at 60 steps with a reward_threshold it can reach
SHORT_CARTPOLE_THRESHOLD_ID = "ggptest/ShortCartPoleThreshold-v0"
if SHORT_CARTPOLE_THRESHOLD_ID not in gym.registry:
    gym.register(SHORT_CARTPOLE_THRESHOLD_ID, entry_point="gymnasium.envs.classic_control.cartpole:CartPoleEnv", max_episode_steps=60,
                 reward_threshold=55.0)


# ----------------------------------------------------------------- acceptance
@pytest.mark.parametrize("algorithm", ["neat", "cne"])
def test_cartpole_reaches_475(algorithm, tmp_path):
    result = train("CartPole-v1", algorithm, generations=30, seed=0, heldout_episodes=20, out=tmp_path / "run")
    assert result.fitness >= 475
    assert result.stopped_by == "fitness_threshold"  # the spec's reward_threshold, not given here
    assert result.generations < 30
    # the held-out figure is reported beside the training fitness, in the result and the files
    assert math.isfinite(result.heldout_mean) and result.heldout_mean > 195  # CartPole-v0's bar
    assert champion_data(result.run_dir)["heldout"]["mean"] == result.heldout_mean
    assert json.loads((result.run_dir / "summary.json").read_text())["heldout_mean"] == result.heldout_mean


def test_neat_reaches_minus_100_on_acrobot(tmp_path):
    result = train("Acrobot-v1", "neat", pop_size=20, generations=40, episodes=2, seed=0, heldout_episodes=5, out=tmp_path / "run")
    assert result.fitness >= -100
    assert result.stopped_by == "fitness_threshold"  # Acrobot-v1's reward_threshold is -100
    assert math.isfinite(result.heldout_mean)


def test_mountain_car_continuous_box_action_improves(tmp_path):
    result = train(
        "MountainCarContinuous-v0", "neat", pop_size=20, generations=5, episodes=1, seed=0, heldout_episodes=0, out=tmp_path / "run"
    )
    rows = read_log(result.run_dir)
    assert len(rows) == 5
    # Doing nothing scores about 0, which a random first generation already finds, so its best
    # is a weak signal; the generation's mean (random throttling costs energy) is the robust one.
    assert rows[-1]["mean"] > rows[0]["mean"] + 20
    assert rows[-1]["best_so_far"] > rows[0]["best"]


#: budgets per game: (train settings, margin by which the final best must beat generation 1's best).
#: Measured: seed 0 clears every margin (Snake by 0.5, the others by 2x or more); seeds 1 and 2
#: clear all but the platformer's (seed 2's first generation is already good there).
GAME_BUDGETS = {
    "ggp/FlappyBird-v0": (dict(pop_size=50, generations=10, episodes=2), 1.0),
    "ggp/Snake-v0": (dict(pop_size=30, generations=8, episodes=2), 1.0),
    # the default opponent seldom lets a random paddle win a point: count points won (score);
    # the margin means at least one more point per episode
    "ggp/Pong-v0": (dict(pop_size=30, generations=8, episodes=1, fitness_key="score"), 0.5),
    "ggp/Platformer-v0": (dict(pop_size=20, generations=4, episodes=1), 10.0),
    "ggp/PlatformerGen-v0": (dict(pop_size=30, generations=5, episodes=1), 10.0),
    "ggp/Platformer-v1": (dict(pop_size=30, generations=5, episodes=1), 10.0),
    "ggp/PlatformerGen-v1": (dict(pop_size=30, generations=5, episodes=1), 10.0),
    # seed 0: best 73 -> 93 balanced steps, and 19 -> 47 without velocities
    "ggp/DoublePole-v0": (dict(pop_size=30, generations=6, episodes=1), 10.0),
    "ggp/DoublePoleNoVel-v0": (dict(pop_size=30, generations=6, episodes=1), 10.0),
}
GGP_IDS = sorted(env_id for env_id in gym.registry if env_id.startswith("ggp/"))


def test_every_ggp_game_has_a_training_budget():
    assert set(GGP_IDS) == set(ggp_envs.ENVS)
    assert set(GGP_IDS) == set(GAME_BUDGETS), "add a budget for each new ggp/ game to GAME_BUDGETS"


@pytest.mark.parametrize("env_id", GGP_IDS)
def test_training_improves_on_each_ggp_game(env_id, tmp_path):
    settings, margin = GAME_BUDGETS.get(env_id, (dict(pop_size=30, generations=8, episodes=2), 1.0))
    result = train(env_id, "neat", seed=0, heldout_episodes=0, out=tmp_path / "run", **settings)
    rows = read_log(result.run_dir)
    assert rows[-1]["best_so_far"] > rows[0]["best"] + margin, [r["best"] for r in rows]
    assert result.fitness == rows[-1]["champion_fitness"] <= rows[-1]["best_so_far"]  # the champion is chosen on validation seeds


def test_dict_observation_env_registered_here_trains_by_id(tmp_path):
    result = train(DICT_ID, "neat", pop_size=40, generations=10, episodes=4, seed=0, heldout_episodes=5, out=tmp_path / "run")
    rows = read_log(result.run_dir)
    assert len(rows) == 10 and result.stopped_by == "generations"
    assert rows[-1]["best_so_far"] > rows[0]["best"] + 3.0
    champion = load_champion(result.run_dir / "champion.json")
    env, adapter = champion.make_env()
    assert adapter.n_inputs == 2 + 4  # pos, and goal one-hot
    assert champion.network.n_inputs == 6 and champion.network.n_outputs == 5
    env.close()


def test_third_party_module_id_imports_its_package(tmp_path, monkeypatch):
    # a package that registers its env on import, reached by "module:Id" without importing it first
    (tmp_path / "ggptest_plugin.py").write_text(
        textwrap.dedent(
            """
            import gymnasium as gym
            if "ggptest/PluginCartPole-v0" not in gym.registry:
                gym.register("ggptest/PluginCartPole-v0",
                             entry_point="gymnasium.envs.classic_control.cartpole:CartPoleEnv",
                             max_episode_steps=60)
            """
        )
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.delitem(sys.modules, "ggptest_plugin", raising=False)
    env_id = "ggptest_plugin:ggptest/PluginCartPole-v0"
    result = train(env_id, "cne", pop_size=10, generations=2, episodes=1, heldout_episodes=2, out=tmp_path / "run")
    assert result.generations == 2
    champion = load_champion(result.run_dir)
    assert champion.env_id == env_id
    assert len(champion.evaluate(episodes=2, seed=0)) == 2


# -------------------------------------------------------------- run directory
def test_run_directory_holds_config_log_checkpoints_and_champion(tmp_path, monkeypatch):
    replaced = []
    real_replace = os.replace

    def spy_replace(src, dst):
        replaced.append(os.path.basename(dst))
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", spy_replace)
    run_dir = tmp_path / "run"
    result = train(
        "CartPole-v1", "neat", seed=4, generations=5, checkpoint_every=1, keep_checkpoints=2, out=run_dir, **FAST
    )
    monkeypatch.undo()

    config = json.loads((run_dir / "config.json").read_text())
    assert config["format"] == "ggp-run" and config["format_version"] == 1
    assert config["env_id"] == "CartPole-v1" and config["env_kwargs"] == SHORT_CARTPOLE
    assert config["train"]["generations"] == 5 and config["train"]["seed"] == 4
    assert config["train"]["episodes"] == 2 and config["train"]["algorithm"] == "neat"
    assert config["algorithm_config"] == NEATConfig(pop_size=20).to_dict()
    assert config["fitness_threshold"] == 475.0  # CartPole-v1's reward_threshold
    assert config["spaces"]["action"] == {"type": "Discrete", "n": 2, "start": 0}

    rows = read_log(run_dir)
    assert [r["generation"] for r in rows] == [1, 2, 3, 4, 5]
    for i, row in enumerate(rows, start=1):
        assert set(row) >= LOG_KEYS
        assert row["evaluations"] == 20 * i
        assert row["min"] <= row["mean"] <= row["best"] <= row["best_so_far"]
        assert isinstance(row["species"], int) and row["species"] >= 1
        assert isinstance(row["compatibility_threshold"], float) and row["compatibility_threshold"] > 0
    assert rows[0]["compatibility_threshold"] == NEATConfig().compatibility_threshold
    assert len({r["compatibility_threshold"] for r in rows}) > 1  # steered toward target_species
    assert [r["best_so_far"] for r in rows] == sorted(r["best_so_far"] for r in rows)
    assert rows[-1]["env_steps"] == result.env_steps

    # the last keep_checkpoints checkpoints
    assert sorted(p.name for p in (run_dir / "checkpoints").iterdir()) == ["checkpoint-000004.json", "checkpoint-000005.json"]

    # champion.json: loads, and its network reproduces the training fitness and the held-out figure
    champion = load_champion(run_dir / "champion.json")
    assert champion.network.to_dict() == result.network.to_dict()
    assert champion.data["fitness"] == result.fitness and champion.data["algorithm"] == "neat"
    assert champion.data["seed"] == 4 and champion.data["generation"] == 5
    champion_figures = (result.fitness, result.validation)
    found = next(r["generation"] for r in rows if (r["champion_fitness"], r["champion_validation"]) == champion_figures)
    env, adapter = champion.make_env()
    seeds = generation_seeds(4, found - 1, 2)  # row g was evaluated before tell: generation g - 1
    assert evaluate_candidate(env, adapter, champion.network, seeds)[0] == result.fitness
    heldout = [evaluate_candidate(env, adapter, champion.network, [s])[0] for s in heldout_seeds(4, 5)]
    env.close()
    assert float(np.mean(heldout)) == result.heldout_mean == champion.data["heldout"]["mean"]
    assert float(np.std(heldout)) == result.heldout_std

    summary = json.loads((run_dir / "summary.json").read_text())
    assert summary == json.loads(json.dumps(result.summary()))

    # every file but the appended log went through a temporary file and a rename; none is left over
    assert {"config.json", "champion.json", "summary.json", "checkpoint-000005.json"} <= set(replaced)
    assert not [p for p in run_dir.rglob("*") if p.name.startswith(".") or p.name.endswith(".tmp")]


# --------------------------------------------------------------- determinism
@pytest.fixture(scope="module", params=["neat", "cne"])
def reference(request, tmp_path_factory):
    """An uninterrupted 6-generation run per algorithm, seed 3."""
    run_dir = tmp_path_factory.mktemp(f"reference-{request.param}") / "run"
    train("CartPole-v1", request.param, seed=3, generations=6, checkpoint_every=2, out=run_dir, **FAST)
    return request.param, run_dir


def test_same_seed_gives_identical_log_and_champion(reference, tmp_path):
    algorithm, ref = reference
    again = train("CartPole-v1", algorithm, seed=3, generations=6, checkpoint_every=2, out=tmp_path / "again", **FAST).run_dir
    assert untimed(read_log(again)) == untimed(read_log(ref))
    assert champion_data(again)["network"] == champion_data(ref)["network"]
    assert champion_data(again)["genome"] == champion_data(ref)["genome"]
    assert summary_untimed(again) == summary_untimed(ref)


def test_different_seed_gives_a_different_run(reference, tmp_path):
    algorithm, ref = reference
    other = train("CartPole-v1", algorithm, seed=4, generations=6, checkpoint_every=2, out=tmp_path / "other", **FAST).run_dir
    assert untimed(read_log(other)) != untimed(read_log(ref))
    assert champion_data(other)["network"] != champion_data(ref)["network"]


# -------------------------------------------------------------------- resume
def test_interrupted_run_resumes_to_the_uninterrupted_result(reference, tmp_path, monkeypatch, capsys, interrupt_generation):
    algorithm, ref = reference
    run_dir = tmp_path / "run"
    interrupt_generation(4, 20)  # during generation 4, after checkpoint 2, before checkpoint 4
    with pytest.raises(KeyboardInterrupt):
        train("CartPole-v1", algorithm, seed=3, generations=6, checkpoint_every=2, out=run_dir, **FAST)
    monkeypatch.undo()
    assert f"ggp resume {run_dir}" in capsys.readouterr().out
    assert not (run_dir / "champion.json").exists()
    assert (run_dir / "checkpoints" / "checkpoint-000003.json").exists()
    assert len(read_log(run_dir)) == 3

    result = resume(run_dir)
    assert result.generations == 6
    assert untimed(read_log(run_dir)) == untimed(read_log(ref))
    assert champion_data(run_dir)["network"] == champion_data(ref)["network"]
    assert champion_data(run_dir)["genome"] == champion_data(ref)["genome"]
    assert summary_untimed(run_dir) == summary_untimed(ref)


def test_resumed_finished_run_with_more_generations_equals_a_longer_run(reference, tmp_path):
    algorithm, ref = reference
    run_dir = tmp_path / "run"
    first = train("CartPole-v1", algorithm, seed=3, generations=4, checkpoint_every=2, out=run_dir, **FAST)
    assert first.generations == 4 and first.stopped_by == "generations"
    result = resume(run_dir, generations=6)
    assert result.generations == 6
    assert json.loads((run_dir / "config.json").read_text())["train"]["generations"] == 6
    assert untimed(read_log(run_dir)) == untimed(read_log(ref))
    assert champion_data(run_dir)["network"] == champion_data(ref)["network"]
    assert summary_untimed(run_dir) == summary_untimed(ref)


# log.jsonl is appended, not replaced atomically, so a crash
# mid-append can leave a torn last line: resume must restore it (from the checkpoint) and
# go on exactly.
def test_a_checkpoint_from_before_the_validation_tie_break_resumes_with_the_strategys_best(tmp_path):
    run_dir = tmp_path / "run"
    train("CartPole-v1", "neat", seed=3, generations=4, validation_episodes=0, checkpoint_every=2, out=run_dir, **FAST)
    last = sorted((run_dir / "checkpoints").glob("checkpoint-*.json"))[-1]
    data = json.loads(last.read_text(encoding="utf-8"))
    del data["trainer"]["champion"]  # as the first version wrote them
    last.write_text(json.dumps(data), encoding="utf-8")
    resume(run_dir, generations=6)
    train("CartPole-v1", "neat", seed=3, generations=6, validation_episodes=0, checkpoint_every=2, out=tmp_path / "straight", **FAST)
    assert champion_data(run_dir)["genome"] == champion_data(tmp_path / "straight")["genome"]


def test_resume_survives_a_torn_last_log_line(reference, tmp_path, monkeypatch, interrupt_generation):
    algorithm, ref = reference
    run_dir = tmp_path / "run"
    interrupt_generation(4, 20)
    with pytest.raises(KeyboardInterrupt):
        train("CartPole-v1", algorithm, seed=3, generations=6, checkpoint_every=2, out=run_dir, **FAST)
    monkeypatch.undo()
    log = run_dir / "log.jsonl"
    log.write_text(log.read_text()[:-25])  # the last line cut short, as by a crash mid-write
    resume(run_dir)
    assert untimed(read_log(run_dir)) == untimed(read_log(ref))


# ------------------------------------------------------------- stop criteria
# ------------------------------------------------------------------ champion
def test_with_validation_top_0_a_tie_at_the_top_is_decided_on_the_validation_seeds(tmp_path, monkeypatch):
    # The earlier rule, still offered. CartPole cut at 60 steps: many candidates reach the 60 ceiling.
    # Validation scores are scripted (the sum of a network's weights) so the test knows which tied
    # candidate must win.
    from ggp_agents.training import champion_policy

    calls = []

    def scripted(self, networks, backend):
        scores = [float(sum(w.sum() for w in network.weights)) for network in networks]
        calls.extend((self.champion["fitness"], score, network.to_dict()) for score, network in zip(scores, networks))
        return scores, 7 * len(networks)

    monkeypatch.setattr(champion_policy.ChampionPolicy, "validation", scripted)
    result = train("CartPole-v1", "neat", seed=0, generations=8, validation_top=0, out=tmp_path / "run", **FAST)
    assert result.fitness == 60.0
    at_top = [(score, net) for fitness, score, net in calls if fitness == result.fitness]
    assert len(at_top) >= 3  # the first champion at 60 and at least two challengers
    best_score, best_net = max(at_top, key=lambda c: c[0])
    assert best_score > at_top[0][0]  # a challenger beat the first champion at 60
    assert champion_data(tmp_path / "run")["network"] == best_net
    assert read_log(tmp_path / "run")[-1]["champion_validation"] == best_score
    # validation changes only the champion: the same evolution, plus the validation episodes' steps (7 a network)
    plain = train("CartPole-v1", "neat", seed=0, generations=8, validation_episodes=0, out=tmp_path / "plain", **FAST)
    rows, plain_rows = read_log(tmp_path / "run"), read_log(tmp_path / "plain")
    assert [(r["best"], r["mean"]) for r in rows] == [(r["best"], r["mean"]) for r in plain_rows]
    assert result.env_steps - plain.env_steps == 7 * len(calls)


def test_without_validation_the_first_to_reach_the_top_stays_champion(tmp_path):
    result = train("CartPole-v1", "neat", seed=1, generations=8, validation_episodes=0, out=tmp_path / "run", **FAST)
    checkpoint = sorted((tmp_path / "run/checkpoints").glob("*.json"))[-1]
    strategy = json.loads(checkpoint.read_text(encoding="utf-8"))["strategy"]
    assert champion_data(tmp_path / "run")["genome"] == strategy["best"]
    assert result.fitness == strategy["best_fitness"] == 60.0
    assert all(row["champion_validation"] is None for row in read_log(tmp_path / "run"))


def test_validation_uses_seeds_apart_from_training_and_held_out():
    from ggp_agents.training import validation_seeds

    valid = set(validation_seeds(0, 50))
    assert len(valid) == 50 and not valid & set(heldout_seeds(0, 50))
    assert not valid & {s for g in range(200) for s in generation_seeds(0, g, 5)}
    assert validation_seeds(0, 5) == validation_seeds(0, 50)[:5]


def test_stops_at_the_generation_limit(tmp_path):
    result = train("CartPole-v1", "cne", generations=3, out=tmp_path / "run", **FAST)
    assert result.stopped_by == "generations" and result.generations == 3
    assert len(read_log(result.run_dir)) == 3


def test_stops_at_the_env_specs_reward_threshold_by_default(tmp_path):
    # the stop needs the champion's confirmation mean to reach the spec's threshold (55 of the 60 steps)
    result = train(SHORT_CARTPOLE_THRESHOLD_ID, "neat", generations=30, out=tmp_path / "run", **FAST)
    rows = read_log(result.run_dir)
    assert result.stopped_by == "fitness_threshold" and result.generations < 30
    assert rows[-1]["threshold_confirmed"] and rows[-1]["champion_confirmation"] >= 55.0 == result.threshold
    assert not any(r["threshold_confirmed"] for r in rows[:-1])
    assert json.loads((result.run_dir / "config.json").read_text())["fitness_threshold"] == 55.0


def test_a_lucky_training_best_does_not_stop_the_run(tmp_path):
    # DictTarget's returns vary much from seed to seed: the earlier rule stopped at generation 4 on a
    # best training fitness of -8.2 (threshold -12), the champion's held-out mean being -18.3
    settings = dict(pop_size=40, generations=8, episodes=4, heldout_episodes=5)
    earlier = train(DICT_THRESHOLD_ID, "neat", validation_top=0, confirmation_episodes=0, out=tmp_path / "earlier", **settings)
    assert earlier.stopped_by == "fitness_threshold" and earlier.fitness >= -12.0 and not earlier.solved
    result = train(DICT_THRESHOLD_ID, "neat", out=tmp_path / "run", **settings)
    assert result.stopped_by == "generations" and result.generations == 8
    assert any(r["best"] >= -12.0 for r in read_log(result.run_dir))


def test_explicit_fitness_threshold_overrides_the_env_specs(tmp_path):
    # any candidate scores above -1000 here, so the first generation already stops the run
    result = train(
        DICT_THRESHOLD_ID, "neat", pop_size=10, generations=30, episodes=1, heldout_episodes=0, fitness_threshold=-1000.0, out=tmp_path / "a"
    )
    assert result.stopped_by == "fitness_threshold" and result.generations == 1
    # on CartPole, 30 replaces the spec's 475
    result = train("CartPole-v1", "neat", generations=30, fitness_threshold=30.0, out=tmp_path / "b", **FAST)
    rows = read_log(result.run_dir)
    assert result.stopped_by == "fitness_threshold" and rows[-1]["champion_confirmation"] >= 30.0 == result.threshold
    assert not any(r["threshold_confirmed"] for r in rows[:-1])
    assert json.loads((result.run_dir / "config.json").read_text())["fitness_threshold"] == 30.0


def test_a_time_limit_that_passes_in_the_first_generation_leaves_no_champion_and_says_how_to_resume(tmp_path):
    from ggp_agents.training.trainer import NoChampionError

    with pytest.raises(NoChampionError, match=r"before the first generation.*no champion yet.*ggp resume .* --time-limit"):
        train("CartPole-v1", "cne", generations=None, time_limit=1e-6, out=tmp_path / "run", **FAST)
    assert not (tmp_path / "run" / "log.jsonl").exists()  # the generation cut in the middle is not logged
    assert (tmp_path / "run" / "checkpoints" / "checkpoint-000000.json").exists()


# ---------------------------------------------------------------- fitness_key
def test_fitness_key_score_logs_info_score(tmp_path, monkeypatch):
    seen = []
    real = SerialBackend.evaluate

    def spy(self, networks, seeds):
        result = real(self, networks, seeds)
        seen.append((networks, list(seeds), result.fitnesses.copy()))
        return result

    monkeypatch.setattr(evaluation.SerialBackend, "evaluate", spy)
    env_id = "ggp/FlappyBird-v0"
    result = train(env_id, "neat", pop_size=20, generations=2, episodes=2, fitness_key="score", heldout_episodes=0, out=tmp_path / "run",
                   backend="serial")
    monkeypatch.undo()
    rows = read_log(result.run_dir)
    seen = [call for call in seen if len(call[0]) == 20]  # the generations (not the champion's validation episodes)
    assert len(seen) == 2

    env = gym.make(env_id)
    adapter = SpaceAdapter(env.observation_space, env.action_space)
    differs_from_return = False
    for (networks, seeds, fitnesses), row in zip(seen, rows):
        assert row["best"] == fitnesses.max() and row["mean"] == pytest.approx(fitnesses.mean())
        for net, fitness in zip(networks, fitnesses):
            scores, returns = [], []
            for s in seeds:
                obs, info = env.reset(seed=s)
                total, done = 0.0, False
                while not done:
                    obs, reward, terminated, truncated, info = env.step(adapter.decode(net.activate(adapter.encode(obs))))
                    total += reward
                    done = terminated or truncated
                scores.append(float(info["score"]))
                returns.append(total)
            assert fitness == np.mean(scores)
            differs_from_return |= fitness != np.mean(returns)
    env.close()
    assert differs_from_return  # the key was really used instead of the return


def test_fitness_key_not_in_info_names_the_available_keys(tmp_path):
    with pytest.raises(FitnessKeyError, match=r"fitness_key='points' is not in the final info of ggp/Snake-v0.*'score'"):
        train("ggp/Snake-v0", "neat", pop_size=5, generations=1, episodes=1, fitness_key="points", out=tmp_path / "run")
    assert issubclass(FitnessKeyError, ValueError)  # a setting error, like other bad input


# ------------------------------------------------------------------ bad input
def test_unknown_env_id_suggests_near_matches(tmp_path):
    with pytest.raises(ValueError, match="did you mean.*'CartPole-v1'"):
        train("CartPol-v1", generations=1, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_unimportable_module_in_env_id_is_named(tmp_path):
    with pytest.raises(ValueError, match="cannot import module 'no_such_ggp_plugin'"):
        train("no_such_ggp_plugin:Foo-v0", generations=1, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_unknown_algorithm_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match="'neat', 'cne'"):
        train("CartPole-v1", "ppo", generations=1, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


@pytest.mark.parametrize("algorithm, config_cls", [("neat", NEATConfig), ("cne", CNEConfig)])
def test_config_field_out_of_range_names_field_and_range(algorithm, config_cls, tmp_path):
    with pytest.raises(ValueError, match=rf"{config_cls.__name__}\.pop_size=1: expected a value in \[2, 100,000\]"):
        train("CartPole-v1", algorithm, pop_size=1, generations=1, out=tmp_path / "run")
    with pytest.raises(ValueError, match=r"TrainConfig\.episodes=0"):
        train("CartPole-v1", algorithm, episodes=0, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_unknown_train_setting_lists_the_known_ones(tmp_path):
    with pytest.raises(TypeError, match="generation_limit") as info:
        train("CartPole-v1", generation_limit=3, out=tmp_path / "run")
    for known in ("generations", "episodes", "seed", "fitness_key", "time_limit"):
        assert known in str(info.value)


def test_env_without_reward_threshold_needs_a_stop(tmp_path):
    with pytest.raises(ValueError, match="no reward_threshold.*generations, time_limit or fitness_threshold"):
        train(DICT_ID, generations=None, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_out_dir_holding_a_run_is_refused_and_left_intact(tmp_path):
    run_dir = train("CartPole-v1", "cne", generations=1, out=tmp_path / "run", **FAST).run_dir
    before = {p.name: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()}
    with pytest.raises(FileExistsError, match="ggp resume"):
        train("CartPole-v1", "cne", generations=2, out=run_dir, **FAST)
    assert {p.name: p.read_bytes() for p in run_dir.rglob("*") if p.is_file()} == before


@pytest.mark.parametrize(
    "env_id, env_kwargs, message",
    [
        ("CartPole-v1", {"bogus": 1}, "cannot make CartPole-v1 with arguments.*bogus"),
        ("ggp/Snake-v0", {"grid_size": 2}, "grid_size"),
    ],
)
def test_env_kwargs_the_env_rejects(env_id, env_kwargs, message, tmp_path):
    with pytest.raises(ValueError, match=message):
        train(env_id, generations=1, env_kwargs=env_kwargs, out=tmp_path / "run")
    assert not (tmp_path / "run").exists()


def test_make_env_passes_kwargs_through():
    env = make_env("ggp/Snake-v0", {"grid_size": 8})
    assert env.unwrapped.grid_size == 8
    env.close()
