"""Platformer levels from files and texts, the level generator, its completability proof, and PlatformerGen-v0."""

import json
import pickle
import subprocess
import sys

import gymnasium as gym
import numpy as np
import pytest

import ggp_envs  # noqa: F401  (registers the ids)
from ggp_envs.platformer import PlatformerEnv, heuristic
from ggp_envs.platformer.generator import DIFFICULTIES, MAX_ITEMS, Difficulty, draw_level, generate, generate_checked
from ggp_envs.platformer.level import ROWS, load_level, parse_level, resolve_level
from ggp_envs.platformer.reachability import find_witness, is_completable, replay


def level_text(grid, time=600, name="test level"):
    return "\n".join(["; a test level", f"@name {name}", f"@time {time}", *grid]) + "\n"


def flat_grid(cols=40, start=2, flag=None, edit=None):
    """Ground rows 13-14, the start and the flag; ``edit(rows)`` changes the rows (lists of chars)."""
    rows = [["."] * cols for _ in range(ROWS)]
    for c in range(cols):
        rows[13][c] = rows[14][c] = "X"
    rows[12][start] = "S"
    rows[4][flag if flag is not None else cols - 6] = "F"
    if edit:
        edit(rows)
    return ["".join(r) for r in rows]


# --------------------------------------------------------------------------------- level files
def test_a_level_file_loads_by_path_steps_and_renders(tmp_path):
    path = tmp_path / "my_level.txt"
    path.write_text(level_text(flat_grid()), encoding="utf-8")
    for level in (str(path), path):
        env = gym.make("ggp/Platformer-v0", level=level, render_mode="rgb_array")
        obs, info = env.reset(seed=0)
        assert info["level"] == 0 and env.unwrapped.level.name == "test level"
        assert env.unwrapped.level.source == str(path)
        for _ in range(5):
            obs, *_ = env.step(3)
        frame = env.render()
        assert frame.shape == (240, 320, 3) and len(np.unique(frame.reshape(-1, 3), axis=0)) > 3
        env.close()


def test_a_level_text_and_a_level_object_play_like_the_file(tmp_path):
    text = level_text(flat_grid())
    path = tmp_path / "lv.txt"
    path.write_text(text, encoding="utf-8")
    runs = []
    for level in (str(path), text, parse_level(text)):
        env = gym.make("ggp/Platformer-v0", level=level)
        obs, _ = env.reset(seed=3)
        runs.append([obs.tolist()] + [env.step(a)[0].tolist() for a in [3] * 30 + [4] * 10])
    assert runs[0] == runs[1] == runs[2]


def test_shipped_levels_survive_to_text_and_back():
    for n in (1, 2, 3):
        lv = load_level(n)
        back = parse_level(lv.to_text(), n)
        assert (back.grid, back.time_limit, back.name, back.rects) == (lv.grid, lv.time_limit, lv.name, lv.rects)
        assert json.loads(json.dumps({"level": lv.to_text()}))["level"] == lv.to_text()


def test_an_env_on_a_level_file_pickles_and_continues_identically(tmp_path):
    path = tmp_path / "lv.txt"
    path.write_text(level_text(flat_grid()), encoding="utf-8")
    env = PlatformerEnv(level=str(path))
    env.reset(seed=1)
    clone = pickle.loads(pickle.dumps(env))
    for a in [3] * 20 + [4] * 10:
        assert env.step(a)[0].tolist() == clone.step(a)[0].tolist()


@pytest.mark.parametrize(
    "text, line, message",
    [
        ("@time 600\n@speed 3\n", 2, "unknown header @speed; expected @name or @time"),
        ("@time soon\n", 1, "@time 'soon' is not a positive integer"),
        ("@time 600\n" + "\n".join(flat_grid()[:3]) + "\n", 4, "expected 15 map rows, got 3"),
        ("@time 600\n" + "\n".join(flat_grid()) + "\n" + "." * 40 + "\n", 17, "expected 15 map rows, got more"),
        ("@time 600\n" + "\n".join(flat_grid()[:5] + ["." * 39] + flat_grid()[6:]), 7, "different lengths"),
        ("@time 600\n" + "\n".join(flat_grid(edit=lambda r: r[7].__setitem__(9, "Z"))), 9, "unknown tile 'Z' at row 7, column 9"),
        ("@time 600\n" + "\n".join(flat_grid(edit=lambda r: r[12].__setitem__(9, "S"))), 14, "exactly one 'S'"),
        ("@time 600\n" + "\n".join(flat_grid(start=30, flag=10)), 6, "must stand right of the start"),
        ("@time 600\n" + "\n".join(r[:12] for r in flat_grid(cols=12, flag=8)), 2, "12 tiles wide; expected 20 to 4096"),
        ("\n".join(flat_grid()) + "\n@time 600\n", 16, "header @time after the map"),
    ],
)
def test_a_bad_level_file_is_an_error_naming_the_file_and_line(tmp_path, text, line, message):
    path = tmp_path / "bad.txt"
    path.write_text(text, encoding="utf-8")
    with pytest.raises(ValueError) as info:
        gym.make("ggp/Platformer-v0", level=str(path))
    assert f"{path}, line {line}: " in str(info.value) and message in str(info.value)


def test_errors_without_a_line_still_name_the_file(tmp_path):
    path = tmp_path / "no_time.txt"
    path.write_text("\n".join(flat_grid()), encoding="utf-8")
    with pytest.raises(ValueError, match=f"{path}: missing @time header"):
        resolve_level(path)
    path.write_text("@time 600\n" + "\n".join(flat_grid(edit=lambda r: r[12].__setitem__(2, "."))), encoding="utf-8")
    with pytest.raises(ValueError, match=r"expected exactly one 'S' \(player start\), found 0 \(none in the map, lines 2-16\)"):
        resolve_level(path)


def test_a_missing_file_or_a_wrong_type_lists_what_level_takes(tmp_path):
    for bad in (str(tmp_path / "nope.txt"), tmp_path, 2.5, None, ["1"]):
        with pytest.raises(ValueError, match=r"invalid level=.*expected one of 1, 2, 3, the path of a level file, a level's text"):
            PlatformerEnv(level=bad)


def test_a_champion_trained_on_a_level_file_records_through_the_cli(tmp_path):
    from ggp_agents import train

    path = tmp_path / "lv.txt"
    path.write_text(level_text(flat_grid(cols=30, flag=22), time=300), encoding="utf-8")
    result = train("ggp/Platformer-v0", "neat", seed=0, pop_size=6, generations=1, episodes=1, heldout_episodes=0,
                   env_kwargs={"level": str(path)}, out=tmp_path / "run", progress=False)
    assert json.loads((result.run_dir / "champion.json").read_text())["env_kwargs"] == {"level": str(path)}
    out = tmp_path / "champion.gif"
    done = subprocess.run([sys.executable, "-m", "ggp_agents", "record", str(result.run_dir), "--out", str(out),
                           "--max-steps", "30"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert out.stat().st_size > 0


# --------------------------------------------------------------------------------- the proof
def test_the_shipped_levels_are_completable():
    for n in (1, 2, 3):
        assert is_completable(load_level(n)), n


def test_a_pit_too_wide_or_a_wall_too_high_is_not_completable():
    def pit(rows):
        for c in range(12, 22):  # 10 tiles: a running jump clears about 7
            rows[13][c] = rows[14][c] = "."

    def wall(rows):
        for r in range(0, 13):  # up to the sky: a held jump rises about 5 tiles, and jumps off a
            rows[r][15] = "H"  # wall's face climb a wall of 9 (the physics lets feet catch on it)

    for edit in (pit, wall):
        level = parse_level(level_text(flat_grid(edit=edit)))
        assert find_witness(level, budget=20_000) is None
        assert not is_completable(level, budget=20_000)
    assert is_completable(parse_level(level_text(flat_grid())))


def test_a_witness_that_does_not_reach_the_flag_proves_nothing():
    level = load_level(1)
    witness = find_witness(level)
    assert replay(level, witness.actions) or not witness.continuous
    assert not replay(level, witness.actions[: len(witness.actions) // 2])
    assert not replay(level, [0] * 100)


# ------------------------------------------------------------------------------- the generator
def test_the_generator_is_deterministic_per_seed():
    for name in DIFFICULTIES:
        a, b = draw_level(np.random.default_rng(5), DIFFICULTIES[name]), draw_level(np.random.default_rng(5), DIFFICULTIES[name])
        assert a == b
        assert draw_level(np.random.default_rng(6), DIFFICULTIES[name]).grid != a.grid
    code = "from ggp_envs.platformer.generator import generate_checked\nprint(generate_checked(7, 'hard').level.to_text())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout == generate_checked(7, "hard").level.to_text() + "\n", "same in a fresh process"


@pytest.mark.parametrize("name, seeds", [("easy", 120), ("medium", 60), ("hard", 60)])
def test_every_generated_level_is_proven_completable(name, seeds):
    attempts = []
    for seed in range(seeds):
        g = generate_checked(seed, name)
        attempts.append(g.attempts)
        assert g.level.cols >= 20 and g.level.flag[1] > g.level.start[1]
        assert len(g.level.coins) + len(g.level.blocks) + len(g.level.enemies) <= MAX_ITEMS
        assert replay(g.level, g.witness.actions), (name, seed)  # the proof, played again in a fresh env
    assert np.mean(attempts) < 1.5, attempts


def test_difficulty_presets_rise_and_knobs_are_checked():
    levels = {name: [generate(seed, name) for seed in range(6)] for name in DIFFICULTIES}
    widths = {name: np.mean([lv.cols for lv in lvs]) for name, lvs in levels.items()}
    assert widths["easy"] < widths["medium"] < widths["hard"]
    assert not any(lv.spikes for lv in levels["easy"]) and any(lv.spikes for lv in levels["hard"])
    assert all(lv.enemies for lv in levels["hard"])
    with pytest.raises(ValueError, match=r"invalid pit_width=\(3, 1\).*low <= high"):
        Difficulty(pit_width=(3, 1))
    with pytest.raises(ValueError, match="invalid difficulty='brutal': expected one of 'easy', 'medium', 'hard'"):
        generate(0, "brutal")
    with pytest.raises(ValueError, match="unknown field"):
        generate(0, {"pits": 3})
    assert generate(0, {"pit_width": [1, 1]}).grid == generate(0, Difficulty(pit_width=(1, 1))).grid


# ------------------------------------------------------------------------------ PlatformerGen-v0
def test_num_levels_bounds_the_levels_played():
    env = gym.make("ggp/PlatformerGen-v0", num_levels=4, start_level=100)
    played, grids = set(), set()
    for seed in range(40):
        _, info = env.reset(seed=seed)
        played.add(info["level"])
        grids.add(env.unwrapped.level.grid)
        assert env.unwrapped.level_index == info["level"]
    assert played == {100, 101, 102, 103} and len(grids) == 4
    env.reset()  # without a seed: still from the set
    assert env.unwrapped.level_index in played


def test_unlimited_levels_differ_and_the_same_seed_plays_the_same_level():
    env = gym.make("ggp/PlatformerGen-v0")
    levels = [env.reset(seed=s)[1]["level"] for s in range(6)]
    assert len(set(levels)) == 6
    assert gym.make("ggp/PlatformerGen-v0").reset(seed=3)[1]["level"] == levels[3]


def test_platformer_gen_arguments_are_checked():
    for kwargs, match in [({"num_levels": -1}, "num_levels"), ({"start_level": 1.5}, "start_level"),
                          ({"difficulty": "brutal"}, "difficulty")]:
        with pytest.raises(ValueError, match=match):
            gym.make("ggp/PlatformerGen-v0", **kwargs)


def test_the_heuristic_reaches_some_easy_flags():
    env = gym.make("ggp/PlatformerGen-v0", num_levels=5)
    flags = 0
    for seed in range(5):
        obs, _ = env.reset(seed=seed)
        while True:
            obs, _, terminated, truncated, info = env.step(heuristic(obs))
            if terminated or truncated:
                break
        flags += info["flag"]
    assert flags >= 1


# ------------------------------------------------------------------------------ level sets
def _trajectory(env, seed, steps=60):
    obs, info = env.reset(seed=seed)
    out = [obs.tolist(), info]
    for t in range(steps):
        obs, reward, terminated, truncated, info = env.step((1, 4, 2)[t % 3])
        out.append((obs.tolist(), reward, terminated, truncated, info))
    return out


@pytest.mark.parametrize("env_id, kwargs", [("ggp/Platformer-v0", {"level": [1, 2, 3]}), ("ggp/PlatformerGen-v0", {"num_levels": 5}),
                                            ("ggp/PlatformerGen-v0", {"start_level": 7})])
def test_seed_level_names_the_level_each_reset_plays(env_id, kwargs):
    env = gym.make(env_id, **kwargs).unwrapped
    played = {env.seed_level(s) for s in range(30)}
    for s in range(30):
        assert env.reset(seed=s)[1]["level"] == env.seed_level(s)
    if "level" in kwargs:
        assert played == {1, 2, 3}
    description = env.level_set()
    assert json.loads(json.dumps(description)) == description and description["summary"]


def test_a_list_of_one_level_plays_exactly_as_that_level_and_a_list_switches_levels_by_seed(tmp_path):
    path = tmp_path / "lv.txt"
    path.write_text(level_text(flat_grid()), encoding="utf-8")
    for level in (2, str(path)):
        assert _trajectory(PlatformerEnv(level=[level]), 5) == _trajectory(PlatformerEnv(level=level), 5)
    mixed = PlatformerEnv(level=[1, str(path)])
    by_seed = {s: mixed.seed_level(s) for s in range(12)}
    assert set(by_seed.values()) == {1, str(path)}
    for s, label in by_seed.items():  # each reset rebuilds the level the seed names, whatever was played before
        assert mixed.reset(seed=s)[1]["level"] == (1 if label == 1 else 0) and mixed.level is mixed.levels[mixed.level_labels.index(label)]
    record = mixed.level_set()
    assert [lv["level"] for lv in record["levels"]] == [1, str(path)] and record["count"] == 2 and record["unseen_kwargs"] is None


def test_a_fixed_set_of_generated_levels_names_the_unseen_ones():
    env = gym.make("ggp/PlatformerGen-v0", num_levels=10, start_level=5, difficulty="medium").unwrapped
    record = env.level_set()
    assert record["summary"] == "generated levels 5-14 (medium)" and record["unseen_kwargs"] == {"start_level": 15, "num_levels": 0}
    assert gym.make("ggp/PlatformerGen-v0").unwrapped.level_set()["unseen_kwargs"] is None  # unlimited: every level is new
    custom = gym.make("ggp/PlatformerGen-v0", num_levels=1, difficulty={"pit_width": [2, 3]}).unwrapped.level_set()
    assert custom["summary"] == "generated level 0 (custom difficulty)" and custom["difficulty_fields"]["pit_width"] == [2, 3]


@pytest.mark.parametrize("bad, message", [
    ([], r"invalid level=\[\]: expected a non-empty list of levels"),
    ([1, 1], r"level 1 is given twice \(items 0 and 1\)"),
    ([1, [2]], "item 1 is a list"),
    ([2, 4], "item 1: invalid level=4: expected one of 1, 2, 3"),
])
def test_a_bad_list_of_levels_is_an_error_naming_the_item(bad, message):
    with pytest.raises(ValueError, match=message):
        gym.make("ggp/Platformer-v0", level=bad)
