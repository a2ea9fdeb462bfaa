"""The scripted-player recorder (the README's current main job) writes videos that decode."""

import numpy as np
import pytest

from ggp_envs import demo

iio = pytest.importorskip("imageio.v3")


def test_demo_records_mp4_gif_and_report(tmp_path):
    assert demo.main(["--out", str(tmp_path), "--games", "Snake", "--max-steps", "40", "--seed", "3"]) == 0
    mp4 = iio.imread(tmp_path / "Snake.mp4")
    gif = iio.imread(tmp_path / "Snake.gif")
    _, result = demo.play("ggp/Snake-v0", seed=3, max_steps=40)
    assert mp4.shape[0] == result["steps"] + 1
    assert gif.shape[0] >= 2
    assert mp4.std() > 0 and not np.array_equal(mp4[0], mp4[-1])
    report = (tmp_path / "report.md").read_text()
    assert "`ggp/Snake-v0`" in report and f"| {result['score']} |" in report
    assert not list(tmp_path.glob(".*")), "temporary files left behind"


def test_demo_rejects_unknown_game(tmp_path, capsys):
    with pytest.raises(SystemExit):
        demo.main(["--out", str(tmp_path), "--games", "Tetris"])
    assert "unknown game(s) Tetris; choose from FlappyBird" in capsys.readouterr().err
