"""What a run may claim: a threshold stop confirmed on fresh seeds, a champion chosen on validation
seeds among each generation's top few, "solved" only on held-out seeds; and resume stays exact.

The env is a one-step game whose return is mostly luck (:class:`NoisyEnv`): no player's expected
return exceeds 0, yet the best of a population on one episode often scores above 1. A threshold
above 0 can only be crossed by luck, so a run that stops on it claims what is not so.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:  # process workers import this module by the id's "test_claims:" prefix
    sys.path.insert(0, str(HERE))

from small_runs import read_log, untimed  # noqa: E402  (tests/agents/small_runs.py, on sys.path above)

from ggp_agents import resume, train  # noqa: E402
from ggp_agents.cli import main  # noqa: E402
from ggp_agents.evaluation import SerialBackend  # noqa: E402
from ggp_agents.neat import NEATConfig  # noqa: E402
from ggp_agents.reports.report import heldout, load_run, summary_rows  # noqa: E402
from ggp_agents.training import TrainConfig, generation_seeds, heldout_seeds, validation_seeds  # noqa: E402


class NoisyEnv(gym.Env):
    """One step of luck: the action's value plus noise that depends on the seed and the action.

    Observation: ``Box(0, 1, (1,))``, always 1. Action: ``Box(-1, 1, (1,))``. Reward: the value
    ``-4 |a - 0.5|`` (at most 0, at a = 0.5) plus ``sqrt(2) sin(97 a + phase)``, the phase drawn at
    reset: noise of mean 0 and standard deviation 1 over seeds, and unlike for two actions on one
    seed (candidates face the same seeds, so noise shared by all of them would rank nobody by luck).
    Episode end: after the one step. ``info["value"]`` is the value without the noise.
    """

    def __init__(self):
        self.observation_space = spaces.Box(0.0, 1.0, (1,), dtype=np.float64)
        self.action_space = spaces.Box(-1.0, 1.0, (1,), dtype=np.float64)
        self.phase = 0.0

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.phase = float(self.np_random.uniform(0.0, 2.0 * np.pi))
        return np.ones(1), {}

    def step(self, action):
        a = float(np.clip(np.asarray(action, dtype=np.float64).reshape(-1)[0], -1.0, 1.0))
        value = -4.0 * abs(a - 0.5)
        return np.ones(1), value + np.sqrt(2.0) * np.sin(97.0 * a + self.phase), True, False, {"value": value}


ENV_ID = "ggptest/Noisy-v0"
#: the id a run is given: the module to import first (so that process workers can make the env), then the id
TASK_ID = f"test_claims:{ENV_ID}"
if ENV_ID not in gym.registry:
    gym.register(ENV_ID, entry_point=NoisyEnv, reward_threshold=1.0)

#: log columns that measure time, so differ between otherwise identical runs
#: the scenarios below (a lucky stop, confirmation attempts before and after generation 9) were found on
#: the trajectories of the paper's fixed compatibility threshold, so they keep it
NOISY = dict(config=NEATConfig(pop_size=30, target_species=0), episodes=1, generations=15, seed=0, heldout_episodes=20)
#: a threshold only luck reaches, and validation on 2 seeds, so that champions reach it on validation
#: too and the confirmation seeds have something to refuse (seed 0: at generations 3 and 13)
LUCKY = dict(NOISY, fitness_threshold=0.8, validation_episodes=2)
#: the rules before validation among the top few and confirmation
EARLIER = dict(validation_top=0, confirmation_episodes=0)


def summary(run_dir):
    return json.loads((Path(run_dir) / "summary.json").read_text(encoding="utf-8"))


def printed(result, capsys) -> str:
    """What ``ggp`` prints about a finished run (``ggp resume`` of a finished run reprints its summary)."""
    capsys.readouterr()
    assert main(["resume", str(result.run_dir), "--quiet"]) == 0
    return capsys.readouterr().out


def num(x: float) -> str:
    """A figure as the ``ggp`` summary prints one that is not a whole number."""
    return f"{x:.2f}"


def report_rows(run_dir) -> dict:
    run = load_run(run_dir)
    return dict(summary_rows(run, heldout(run, None)))


def spy_evaluate(monkeypatch) -> list:
    """Record every SerialBackend.evaluate and BatchedBackend.evaluate call (``auto``'s single-process
    backends): (network dicts, seeds, fitnesses, steps)."""
    from ggp_agents.evaluation.batched import BatchedBackend

    calls = []
    for cls in (SerialBackend, BatchedBackend):

        def spy(self, networks, seeds, real=cls.evaluate):
            result = real(self, networks, seeds)
            calls.append(([n.to_dict() for n in networks], list(seeds), result.fitnesses.tolist(), result.steps))
            return result

        monkeypatch.setattr(cls, "evaluate", spy)
    return calls


# ------------------------------------------------------------------ the stop
def test_a_lucky_training_best_stops_the_run_only_if_fresh_seeds_confirm_it(tmp_path, monkeypatch):
    from ggp_agents.training import confirmation_seeds

    calls = spy_evaluate(monkeypatch)
    result = train(ENV_ID, out=tmp_path / "run", **LUCKY)
    monkeypatch.undo()
    rows = read_log(result.run_dir)
    assert result.stopped_by == "generations" and result.generations == 15
    # each test of a champion on seeds of its own: neither the validation seeds it was chosen on nor an earlier test's
    tests = [seeds for networks, seeds, *_ in calls if len(seeds) == 20]
    assert len(tests) == 2 and tests == [confirmation_seeds(0, attempt, 20) for attempt in range(2)]
    # the earlier rules stop on the first lucky training fitness (the evolution is the same: only the
    # champion and the stop differ)
    earlier = train(ENV_ID, out=tmp_path / "earlier", **LUCKY, **EARLIER)
    assert earlier.stopped_by == "fitness_threshold" and earlier.generations < 15
    assert earlier.fitness >= 0.8 > earlier.heldout_mean
    assert [r["best"] for r in read_log(earlier.run_dir)] == [r["best"] for r in rows[: earlier.generations]]
    tested = [r for r in rows if r["champion_confirmation"] is not None]
    assert tested, "no champion reached the threshold on its validation seeds"
    # a champion is tested when its validation mean reaches the threshold, and the fresh seeds refused every one
    assert all(r["champion_validation"] >= 0.8 > r["champion_confirmation"] for r in tested)
    assert not any(r["threshold_confirmed"] for r in rows)
    assert all(r["champion_validation"] < 0.8 for r in rows if r["champion_confirmation"] is None)


def test_a_run_stops_on_the_threshold_when_fresh_seeds_confirm_it(tmp_path):
    result = train(ENV_ID, fitness_threshold=-1.5, out=tmp_path / "run", **NOISY)
    rows = read_log(result.run_dir)
    assert result.stopped_by == "fitness_threshold" and result.generations < 15
    assert rows[-1]["threshold_confirmed"] and rows[-1]["champion_confirmation"] == result.confirmation >= -1.5
    assert not any(r["threshold_confirmed"] for r in rows[:-1])
    assert result.solved and result.heldout_mean >= -1.5


def test_the_confirmation_seeds_are_fresh_for_every_attempt_and_apart_from_the_other_streams():
    from ggp_agents.training import confirmation_seeds

    attempts = [set(confirmation_seeds(0, a, 20)) for a in range(20)]
    every = set().union(*attempts)
    assert len(every) == 20 * 20  # no seed in two attempts
    assert not every & set(validation_seeds(0, 100))
    assert not every & set(heldout_seeds(0, 100))
    assert not every & {s for g in range(200) for s in generation_seeds(0, g, 5)}
    assert confirmation_seeds(0, 3, 5) == confirmation_seeds(0, 3, 20)[:5] != confirmation_seeds(1, 3, 5)


# -------------------------------------------------------------- the champion
def test_the_champion_is_the_best_on_validation_seeds_among_each_generations_top_few(tmp_path, monkeypatch):
    calls = spy_evaluate(monkeypatch)
    result = train(ENV_ID, generations=10, out=tmp_path / "run", **{k: v for k, v in NOISY.items() if k != "generations"})
    monkeypatch.undo()
    valid = validation_seeds(0, TrainConfig().validation_episodes)
    champion_net = json.loads((tmp_path / "run/champion.json").read_text())["network"]

    bar, best, generation, validated = -np.inf, None, None, []
    for networks, seeds, fitnesses, _ in calls:
        if len(networks) == 30:  # a generation
            generation = (networks, fitnesses)
            continue
        if seeds != valid:
            continue  # a confirmation
        nets, f = generation
        order = np.argsort(-np.asarray(f), kind="stable")[:3]
        top = [(nets[i], f[i]) for i in order]
        for net, score in zip(networks, fitnesses):
            training = [fit for n, fit in top if n == net]
            assert training, "a validated candidate is not among its generation's top 3 by training fitness"
            training = training[0]
            assert training >= bar  # and its training fitness reaches the champion's validation mean
            validated.append(score)
            if best is None or score > best[0]:
                best = (score, net, training)
        bar = best[0]
    assert len(validated) >= 10 and any(len(c[0]) == 3 for c in calls)  # the top 3 are validated, not only ties
    # the champion: the best validation mean of all (not the best training fitness)
    assert (result.validation, champion_net, result.fitness) == best
    assert result.fitness < max(r["best"] for r in read_log(result.run_dir))
    # the validation and confirmation episodes (one step each here) are counted in the env steps
    assert result.env_steps == sum(steps for *_, steps in calls) == sum(len(c[0]) * len(c[1]) for c in calls)


# --------------------------------------------------------------- the summary
def test_the_summary_says_solved_only_when_the_held_out_mean_meets_the_threshold(tmp_path, capsys):
    # solved: held-out reaches the threshold
    solved = train(ENV_ID, fitness_threshold=-1.5, out=tmp_path / "solved", **NOISY)
    assert solved.solved is True and summary(solved.run_dir)["solved"] is True and summary(solved.run_dir)["threshold"] == -1.5
    out = printed(solved, capsys)
    assert f"-1.50: solved (held-out {num(solved.heldout_mean)} ≥ -1.50)" in out and "note:" not in out
    assert re.match(r"-1\.5: solved \(held-out -?[\d.]+ ≥ -1\.5\)$", report_rows(solved.run_dir)["Threshold"])

    # a run that stops for another reason falls short without having claimed anything
    plain = train(ENV_ID, out=tmp_path / "plain", **LUCKY)
    assert plain.stopped_by == "generations" and plain.solved is False
    out = printed(plain, capsys)
    assert "0.80: not solved" in out and "note:" not in out
    assert "overstated" not in report_rows(plain.run_dir)["Threshold"]

    # the earlier rules stop on a lucky training fitness: held-out falls short, and the summary says so
    earlier = train(ENV_ID, out=tmp_path / "earlier", **LUCKY, **EARLIER)
    assert earlier.stopped_by == "fitness_threshold" and earlier.solved is False and summary(earlier.run_dir)["solved"] is False
    out = printed(earlier, capsys)
    held = num(earlier.heldout_mean)
    assert f"0.80: not solved (held-out {held} < 0.80)" in out
    assert f"note: held-out {held} is below the threshold 0.80 the run stopped on: the training fitness {num(earlier.fitness)} " \
           "overstated the champion" in out
    assert "not solved" in report_rows(earlier.run_dir)["Threshold"] and "overstated" in report_rows(earlier.run_dir)["Threshold"]

    # confirmed on a single episode, a lucky champion still stops the run: held-out tells
    thin = train(ENV_ID, confirmation_episodes=1, out=tmp_path / "thin", **LUCKY)
    assert thin.stopped_by == "fitness_threshold" and thin.confirmation >= 0.8 and thin.solved is False
    out = printed(thin, capsys)
    assert f"confirmed: the champion's {num(thin.confirmation)} on 1 fresh confirmation seed ≥ 0.80)" in out
    assert f"its confirmation mean {num(thin.confirmation)} overstated the champion" in out

    # no held-out episodes: no verdict
    unchecked = train(ENV_ID, fitness_threshold=-1.5, out=tmp_path / "unchecked", **dict(NOISY, heldout_episodes=0))
    assert unchecked.solved is None and "-1.50: not checked on held-out seeds" in printed(unchecked, capsys)


# ------------------------------------------------------------------- resume
def test_an_interrupted_run_resumes_to_the_uninterrupted_result_confirmations_included(tmp_path, monkeypatch, interrupt_generation):
    straight = train(ENV_ID, checkpoint_every=5, out=tmp_path / "straight", **LUCKY)
    rows = read_log(straight.run_dir)
    figures = [None] + [r["champion_confirmation"] for r in rows]
    attempts = [r["generation"] for r, before in zip(rows, figures) if r["champion_confirmation"] not in (None, before)]
    assert attempts[0] < 9 < attempts[1]  # one confirmation attempt before the interrupt, one after

    run_dir = tmp_path / "run"
    interrupt_generation(9, 30)
    with pytest.raises(KeyboardInterrupt):
        train(ENV_ID, checkpoint_every=5, out=run_dir, **LUCKY)
    monkeypatch.undo()
    state = json.loads((run_dir / "checkpoints/checkpoint-000008.json").read_text())["trainer"]  # written on Ctrl-C
    assert state["confirmation_attempts"] == 1 and state["champion"]["confirmation"] is not None

    result = resume(run_dir)
    assert untimed(read_log(run_dir)) == untimed(rows)  # the second attempt on the second attempt's seeds
    assert json.loads((run_dir / "champion.json").read_text())["genome"] == json.loads((straight.run_dir / "champion.json").read_text())["genome"]
    assert {k: v for k, v in summary(run_dir).items() if k != "elapsed"} == {k: v for k, v in summary(straight.run_dir).items() if k != "elapsed"}
    assert result.confirmation == straight.confirmation


def test_a_run_from_before_confirmation_resumes_by_the_rules_it_started_with(tmp_path):
    settings = dict(NOISY, fitness_threshold=5.0, checkpoint_every=2)  # beyond luck: the generations stop both
    run_dir = tmp_path / "run"
    train(ENV_ID, out=run_dir, **dict(settings, generations=4), **EARLIER)
    # as the version before wrote them: no validation_top nor confirmation_episodes in config.json, no
    # confirmation attempts in the checkpoint, no confirmation in its champion
    config = json.loads((run_dir / "config.json").read_text())
    for name in EARLIER:
        del config["train"][name]
    (run_dir / "config.json").write_text(json.dumps(config))
    last = sorted((run_dir / "checkpoints").glob("checkpoint-*.json"))[-1]
    data = json.loads(last.read_text())
    del data["trainer"]["confirmation_attempts"]
    if data["trainer"]["champion"] is not None:
        del data["trainer"]["champion"]["confirmation"]
    last.write_text(json.dumps(data))

    resume(run_dir, generations=8)
    straight = train(ENV_ID, out=tmp_path / "straight", **dict(settings, generations=8), **EARLIER)
    assert untimed(read_log(run_dir)) == untimed(read_log(straight.run_dir))
    assert json.loads((run_dir / "config.json").read_text())["train"]["validation_top"] == 0


# ------------------------------------------------------------------ backends
def test_the_process_backend_gives_the_serial_run_validation_and_confirmation_included(tmp_path):
    serial = train(TASK_ID, backend="serial", out=tmp_path / "serial", **LUCKY)
    process = train(TASK_ID, backend="process", workers=2, out=tmp_path / "process", **LUCKY)
    assert any(r["champion_confirmation"] is not None for r in read_log(serial.run_dir))
    assert untimed(read_log(process.run_dir)) == untimed(read_log(serial.run_dir))
    assert process.summary() | {"elapsed": 0} == serial.summary() | {"elapsed": 0}
