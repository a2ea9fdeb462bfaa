"""Self-play on the two-player Pong: training by id, the match schedule, the hall of fame, resume, recording.

Every run has a fixed seed and a small budget; only the serial evaluator exists for self-play.
"""

import json
import shutil

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from small_runs import read_log, untimed  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

import ggp_envs  # noqa: F401  (registers ggp/Pong-v0 and, in PettingZoo, ggp/pong_v0)
from ggp_agents import load_champion, resume, train
from ggp_agents.envs import resolve
from ggp_agents.evaluation import evaluate_candidate
from ggp_agents.network import Network
from ggp_agents.reports.record import record_match
from ggp_agents.selfplay import (
    COMPUTER,
    HallOfFame,
    SelfPlayBackend,
    SelfPlayConfig,
    SelfPlayTask,
    match_schedule,
    play_match,
)
from ggp_agents.spaces import SpaceAdapter
from ggp_envs import pong_v0

ID = "ggp/pong_v0"
SELFPLAY_KEYS = {"win_rate_computer", "win_rate_hall_of_fame", "point_difference_computer", "point_difference_hall_of_fame", "hall_of_fame"}
#: a quick self-play run: 3-point matches (the default), one seed per generation
FAST = dict(pop_size=12, episodes=1, heldout_episodes=2)
ADAPTER = SpaceAdapter(spaces.Box(-1.0, 1.0, (7,), np.float32), spaces.Discrete(3))


def random_network(seed: int, hidden: int = 6) -> Network:
    """A random 7-hidden-3 tanh network: plays badly but not trivially (it moves and sometimes returns)."""
    rng = np.random.default_rng(seed)
    return Network(
        7, 3,
        (rng.normal(0, 1.5, (7, hidden)), rng.normal(0, 1.5, (7 + hidden, 3))),
        (rng.normal(0, 0.5, hidden), rng.normal(0, 0.5, 3)),
        hidden_activation="tanh", output_activation="tanh",
    )


def follower_network() -> Network:
    """Moves towards the ball's height: output 0 (up) grows with own_y - ball_y, output 2 (down) with the opposite."""
    w = np.zeros((7, 3))
    w[0, 0], w[4, 0] = 1.0, -1.0
    w[0, 2], w[4, 2] = -1.0, 1.0
    b = np.array([-0.02, 0.0, -0.02])
    return Network(7, 3, (w,), (b,), output_activation="identity")


# ------------------------------------------------------------------- training by id
@pytest.mark.parametrize("algorithm", ["neat", "cne"])
def test_selfplay_run_logs_win_rates_per_generation_and_writes_champion(algorithm, tmp_path):
    result = train(ID, algorithm, generations=3, seed=0, out=tmp_path / "run", **FAST)
    rows = read_log(result.run_dir)
    assert [r["generation"] for r in rows] == [1, 2, 3]
    for i, row in enumerate(rows):
        assert SELFPLAY_KEYS <= set(row)
        assert 0.0 <= row["win_rate_computer"] <= 1.0
        assert row["hall_of_fame"] == i  # one champion joins per generation
        if i == 0:
            assert row["win_rate_hall_of_fame"] is None  # nobody to play yet
        else:
            assert 0.0 <= row["win_rate_hall_of_fame"] <= 1.0
    champion = load_champion(result.run_dir / "champion.json")
    assert champion.env_id == ID and champion.data["algorithm"] == algorithm
    assert champion.data["spaces"] == ADAPTER.signature()
    config = json.loads((result.run_dir / "config.json").read_text())
    assert config["fitness_threshold"] is None  # no reward_threshold for a two-player id
    # the held-out figure is the champion against the computer on fresh seeds, in 3-point matches
    assert -3.0 <= result.heldout_mean <= 3.0


def test_selfplay_improves_win_rate_against_the_computer_over_first_generation(tmp_path):
    # Measured (seed 0): over the 20 fixed log matches, generation 1's best wins 5 % with a mean
    # point difference of -2.35; from generation 8 on the best wins 70-75 % at about +1.
    # (Seeds 1 and 2 get there later, after 15 and more generations.)
    result = train(ID, "neat", pop_size=40, generations=10, episodes=2, seed=0, heldout_episodes=0, out=tmp_path / "run")
    rows = read_log(result.run_dir)
    first, best = rows[0], max(rows[1:], key=lambda r: r["point_difference_computer"])
    assert best["win_rate_computer"] >= first["win_rate_computer"] + 0.5
    assert best["point_difference_computer"] >= first["point_difference_computer"] + 2.0


# ---------------------------------------------------------------- determinism, resume
@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted 5-generation self-play run, seed 2, checkpoints every 2 generations."""
    run_dir = tmp_path_factory.mktemp("reference") / "run"
    train(ID, "neat", seed=2, generations=5, checkpoint_every=2, out=run_dir, **FAST)
    return run_dir


def test_same_seed_gives_identical_logs_and_champion(reference, tmp_path):
    again = train(ID, "neat", seed=2, generations=5, checkpoint_every=2, out=tmp_path / "again", **FAST).run_dir
    assert untimed(read_log(again)) == untimed(read_log(reference))
    assert json.loads((again / "champion.json").read_text())["network"] == json.loads((reference / "champion.json").read_text())["network"]


def test_interrupted_run_resumes_to_the_uninterrupted_result_hall_of_fame_included(reference, tmp_path, monkeypatch):
    real = SelfPlayBackend.evaluate
    calls = {"n": 0}

    def evaluate(self, networks, seeds):
        calls["n"] += 1
        if calls["n"] == 4:  # during generation 4: after checkpoint 2 (and the Ctrl-C one at 3)
            raise KeyboardInterrupt
        return real(self, networks, seeds)

    monkeypatch.setattr(SelfPlayBackend, "evaluate", evaluate)
    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(ID, "neat", seed=2, generations=5, checkpoint_every=2, out=run_dir, **FAST)
    monkeypatch.undo()
    checkpoint = json.loads((run_dir / "checkpoints" / "checkpoint-000003.json").read_text())
    members = checkpoint["backend"]["hall_of_fame"]["members"]
    assert [m["generation"] for m in members] == [0, 1, 2]  # the hall of fame is in the checkpoint

    resume(run_dir)
    assert untimed(read_log(run_dir)) == untimed(read_log(reference))
    assert json.loads((run_dir / "champion.json").read_text())["network"] == json.loads((reference / "champion.json").read_text())["network"]



def _corrupt_members(edit):
    def apply(hof):
        edit(hof["members"][0])
    return apply


@pytest.mark.parametrize(
    "edit, message",
    [
        (lambda hof: hof.pop("offered"), r"hall_of_fame\.offered must be a whole number >= 0, found None"),
        (lambda hof: hof.update(members={"a": 1}), r"hall_of_fame\.members must be an array"),
        (lambda hof: hof.update(offered=1), r"hall_of_fame\.members holds 5 champions but only 1 were offered"),
        (_corrupt_members(lambda m: m.pop("network")), r"hall_of_fame\.members\[0\] must be an object with the fields 'generation' and 'network'"),
        (_corrupt_members(lambda m: m.update(generation=-4)), r"hall_of_fame\.members\[0\]\.generation must be a whole number >= 0, found -4"),
        (_corrupt_members(lambda m: m["network"]["biases"][0].__setitem__(0, "NaN")),
         r"hall_of_fame\.members\[0\]\.network: field 'network\.biases\[0\]' holds NaN or infinite values"),
        (_corrupt_members(lambda m: m["network"].update(n_inputs=3)), r"hall_of_fame\.members\[0\]\.network: not a valid network description"),
    ],
)
def test_a_corrupt_hall_of_fame_in_a_checkpoint_is_an_error_naming_the_file_and_field(reference, tmp_path, edit, message):
    run_dir = tmp_path / "run"
    shutil.copytree(reference, run_dir)
    newest = max((run_dir / "checkpoints").glob("checkpoint-*.json"))
    data = json.loads(newest.read_text())
    edit(data["backend"]["hall_of_fame"])
    newest.write_text(json.dumps(data))
    def kept():  # what the run has made so far (config.json takes the new stop setting)
        return {p.name: p.read_bytes() for p in run_dir.rglob("*") if p.is_file() and p.name not in ("run.lock", "config.json")}

    before = kept()
    with pytest.raises(ValueError, match=rf"{newest.name}: field 'backend' is not a selfplay state this ggp reads: {message}"):
        resume(run_dir, generations=6)
    assert kept() == before  # nothing rewritten or deleted


def test_hall_of_fame_members_must_fit_the_game_and_a_bad_state_changes_nothing():
    hof = HallOfFame(size=3)
    hof.offer(0, random_network(0))
    state = json.loads(json.dumps(hof.state_dict()))
    other = HallOfFame(size=3)
    other.offer(5, random_network(1))
    with pytest.raises(ValueError, match=r"hall_of_fame\.members\[0\]\.network has n_inputs=7; this run's game needs 8"):
        other.load_state_dict(state, n_inputs=8, n_outputs=3)
    assert [g for g, _ in other.members] == [5] and other.offered == 1
    other.load_state_dict(state, n_inputs=7, n_outputs=3)
    assert [g for g, _ in other.members] == [0]


# ------------------------------------------------------------------- matches, fitness
def test_schedule_alternates_sides_and_gives_every_seed_the_same_opponents_from_both_sides():
    seeds = [11, 22, 33]
    matches = match_schedule(seeds, hall_of_fame_size=5, opponents=2)
    assert matches == match_schedule(seeds, 5, 2)  # deterministic from the seeds
    assert [m.seed for m in matches] == [s for s in seeds for _ in range(6)]
    for s in seeds:
        mine = [(m.opponent, m.side) for m in matches if m.seed == s]
        assert mine[:2] == [(COMPUTER, 0), (COMPUTER, 1)]
        opponents = {o for o, _ in mine[2:]}
        assert len(opponents) == 2 and opponents <= set(range(5))
        assert sorted(mine[2:]) == sorted((o, side) for o in opponents for side in (0, 1))
    # a hall of fame smaller than `opponents` is played in full; an empty one not at all
    assert {m.opponent for m in match_schedule([5], 1, 3)} == {COMPUTER, 0}
    assert {m.opponent for m in match_schedule([5], 0, 3)} == {COMPUTER}
    assert match_schedule([1, 2], 8, 2) != match_schedule([1, 3], 8, 2)


def test_network_against_itself_on_mirrored_sides_scores_zero_point_difference():
    for seed in range(4):
        net = random_network(seed)
        as_left = play_match(net, net, seed, 0, ADAPTER)
        as_right = play_match(net, net, seed, 1, ADAPTER)
        assert as_left.frames == as_right.frames  # the same game, seen from either side
        assert as_left.difference == -as_right.difference
        assert as_left.difference + as_right.difference == 0
        assert (as_left.returns, as_left.opponent_returns) == (as_right.opponent_returns, as_right.returns)


def test_fitness_of_a_network_against_a_hall_of_fame_of_itself_is_its_computer_score_and_save_rates(tmp_path):
    net = random_network(7)
    backend = SelfPlayBackend(SelfPlayTask(ID), config=SelfPlayConfig(computer_weight=0.5, save_weight=0.0))
    backend.hall_of_fame.offer(0, net)
    matches = backend.schedule([123])
    (fitness,), _ = backend.fitnesses([net], matches)
    computer = [backend.play(net, COMPUTER, 123, side).difference for side in (0, 1)]
    assert fitness == pytest.approx(0.5 * np.mean(computer) + 0.5 * 0.0)  # the self-play half is exactly 0


def test_match_is_the_two_player_env_with_the_same_seed_and_actions():
    a, b = random_network(1), follower_network()
    for seed in (0, 1, 2):
        result = play_match(a, b, seed, 0, ADAPTER, target_score=3)
        env = pong_v0.parallel_env(target_score=3)
        obs, infos = env.reset(seed=seed)
        frames = 0
        while env.agents:
            actions = {"paddle_0": ADAPTER.decode(a.activate(obs["paddle_0"])), "paddle_1": ADAPTER.decode(b.activate(obs["paddle_1"]))}
            obs, _, _, _, infos = env.step(actions)
            frames += 1
        assert (result.points, result.opponent_points, result.frames) == (infos["paddle_0"]["score"], infos["paddle_1"]["score"], frames)


def test_match_against_the_computer_on_the_right_is_an_episode_of_single_player_pong():
    net = follower_network()
    env = gym.make("ggp/Pong-v0", target_score=3)
    for seed in (0, 5):
        result = play_match(net, COMPUTER, seed, 0, ADAPTER, target_score=3)
        episode_return, steps = evaluate_candidate(env, ADAPTER, net, [seed])
        assert (result.difference, result.frames) == (episode_return, steps)
        assert result.returns > 0  # the follower returns balls: the match is not a trivial 0-3


# ------------------------------------------------------------------------ hall of fame
def test_hall_of_fame_is_capped_keeps_the_most_recent_and_takes_every_kth():
    hof = HallOfFame(size=3, every=2)
    nets = [random_network(i) for i in range(9)]
    taken = [hof.offer(g, n) for g, n in enumerate(nets)]
    assert taken == [True, False] * 4 + [True]
    assert [g for g, _ in hof.members] == [4, 6, 8]
    assert len(hof) == 3

    again = HallOfFame(size=3, every=2)
    again.load_state_dict(json.loads(json.dumps(hof.state_dict())))
    assert again.state_dict() == hof.state_dict()
    x = np.linspace(-1, 1, 7)
    assert all(np.array_equal(p.activate(x), q.activate(x)) for p, q in zip(again.networks(), hof.networks()))


def test_backend_hall_of_fame_stays_capped_over_generations():
    backend = SelfPlayBackend(SelfPlayTask(ID), config=SelfPlayConfig(hall_of_fame_size=2, opponents=5, log_matches=2))

    class Strategy:  # what after_generation reads: the generation just told
        generation = 0

    for g in range(4):
        nets = [random_network(10 * g + i) for i in range(3)]
        result = backend.evaluate(nets, [g])
        Strategy.generation = g + 1
        row = backend.after_generation(Strategy, result)
        assert row["hall_of_fame"] == min(g, 2)
        assert backend.hall_of_fame.members[-1][1] is nets[int(np.argmax(result.fitnesses))]
    assert [g for g, _ in backend.hall_of_fame.members] == [2, 3]


def test_selfplay_settings_reach_the_matches_the_run_files_and_a_resume(tmp_path, monkeypatch):
    settings = {"hall_of_fame_size": 2, "opponents": 1, "target_score": 2, "log_matches": 4}
    ref = train(ID, "neat", seed=2, generations=4, checkpoint_every=2, out=tmp_path / "ref", selfplay=settings, **FAST).run_dir
    config = json.loads((ref / "config.json").read_text())
    assert {k: config["selfplay_config"][k] for k in settings} == settings
    rows = read_log(ref)
    assert max(r["hall_of_fame"] for r in rows) == 2  # capped at the setting, not the default 10
    default = train(ID, "neat", seed=2, generations=4, out=tmp_path / "default", **FAST).run_dir
    assert untimed(read_log(default)) != untimed(rows)  # other settings, another run
    # a resumed run reads the settings back from config.json
    real, calls = SelfPlayBackend.evaluate, {"n": 0}

    def evaluate(self, networks, seeds):
        calls["n"] += 1
        if calls["n"] == 4:
            raise KeyboardInterrupt
        return real(self, networks, seeds)

    monkeypatch.setattr(SelfPlayBackend, "evaluate", evaluate)
    run_dir = tmp_path / "run"
    with pytest.raises(KeyboardInterrupt):
        train(ID, "neat", seed=2, generations=4, checkpoint_every=2, out=run_dir, selfplay=settings, **FAST)
    monkeypatch.undo()
    resume(run_dir)
    assert untimed(read_log(run_dir)) == untimed(rows)


def test_selfplay_settings_from_a_toml_file_and_their_errors(tmp_path):
    path = tmp_path / "selfplay.toml"
    path.write_text("hall_of_fame_size = 3\nopponents = 1\n", encoding="utf-8")
    run = train(ID, "neat", generations=1, out=tmp_path / "a", selfplay=path, **FAST).run_dir
    assert json.loads((run / "config.json").read_text())["selfplay_config"]["hall_of_fame_size"] == 3
    with pytest.raises(ValueError, match="unknown SelfPlayConfig field"):
        train(ID, "neat", generations=1, out=tmp_path / "b", selfplay={"hall_size": 3}, **FAST)
    with pytest.raises(ValueError, match="hall_of_fame_size"):
        train(ID, "neat", generations=1, out=tmp_path / "c", selfplay={"hall_of_fame_size": 0}, **FAST)
    with pytest.raises(ValueError, match="two-player ids .*ggp/pong_v0.*CartPole-v1 is a one-player env"):
        train("CartPole-v1", "neat", generations=1, out=tmp_path / "d", selfplay={"opponents": 1})
    assert not (tmp_path / "b").exists() and not (tmp_path / "d").exists()


# ------------------------------------------------------------------------- bad input
def test_unknown_two_player_env_id_is_refused_naming_the_selfplay_ids(tmp_path):
    with pytest.raises(ValueError, match=r"unknown two-player env id 'ggp/pong_v9'.*ggp/pong_v0"):
        train("ggp/pong_v9", "neat", generations=1, out=tmp_path / "a")
    with pytest.raises(ValueError, match=r"unknown two-player env id 'ggp/pongg_v0'.*did you mean 'ggp/pong_v0'"):
        train("ggp/pongg_v0", "neat", generations=1, out=tmp_path / "b")
    with pytest.raises(ValueError, match=r"'butterfly/pistonball_v6' is a PettingZoo env, but self-play trains only on ggp/pong_v0"):
        train("butterfly/pistonball_v6", "neat", generations=1, out=tmp_path / "c")
    assert not any((tmp_path / d).exists() for d in "abc")
    assert resolve(ID).two_player and resolve("ggp/pong-v0").env_id == ID  # PettingZoo's spelling is ours
    assert not resolve("ggp/Pong-v0").two_player and not resolve("CartPole-v1").two_player


def test_bad_selfplay_settings_are_named(tmp_path):
    with pytest.raises(ValueError, match="cannot make ggp/pong_v0 with arguments.*target_score"):
        train(ID, "neat", env_kwargs={"target_score": 0}, generations=1, out=tmp_path / "a")
    with pytest.raises(ValueError, match="fitness_key='score' does not apply to self-play"):
        train(ID, "neat", fitness_key="score", generations=1, out=tmp_path / "b", **FAST)
    with pytest.raises(ValueError, match="self-play .* evaluates serially: use backend='serial', not 'process'"):
        train(ID, "neat", backend="process", generations=1, out=tmp_path / "c", **FAST)
    with pytest.raises(ValueError, match=r"invalid SelfPlayConfig.computer_weight=1.5"):
        SelfPlayConfig(computer_weight=1.5)


# ------------------------------------------------------------------------- recording
def test_record_match_writes_champion_against_computer_and_against_itself(reference, tmp_path):
    champion = reference / "champion.json"
    gif = record_match(champion, tmp_path / "computer.gif", opponent="computer", seed=1, max_cycles=40)
    mp4 = record_match(champion, tmp_path / "mirror.mp4", opponent="champion", seed=1, max_cycles=40)
    from PIL import Image

    with Image.open(gif) as im:
        assert im.size == (320, 240) and im.n_frames >= 20  # 41 frames at 60 fps, every 2nd kept for GIF
    assert mp4.stat().st_size > 0
    with pytest.raises(ValueError, match="unknown video format"):
        record_match(champion, tmp_path / "x.avi")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["computer.gif", "mirror.mp4"]


def test_report_of_a_selfplay_run_plots_the_win_rates(reference, tmp_path):
    import shutil

    from ggp_agents.reports import write_report

    run_dir = tmp_path / "copy"
    shutil.copytree(reference, run_dir)
    html, md = write_report(run_dir, video=False)
    text = md.read_text(encoding="utf-8")
    assert "## Win rates" in text and "report_files/win_rates.png" in text
    assert (run_dir / "report_files" / "win_rates.png").stat().st_size > 0
