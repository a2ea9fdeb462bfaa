"""Reports: videos of champions, network drawings, and report.html / report.md of real runs."""

from __future__ import annotations

import html.parser
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from gymnasium import spaces
from small_runs import train_small  # tests/agents/small_runs.py (pytest puts this folder on sys.path)

from ggp_agents.champion import load_champion, save_champion
from ggp_agents.envs import make_env
from ggp_agents.evaluation import run_episode
from ggp_agents.neat.genome import Genome, compile_genome
from ggp_agents.network import Network
from ggp_agents.reports import draw_network, drawing, main_record, main_report, network_graph, record, write_report
from ggp_agents.reports.drawing import BIAS
from ggp_agents.reports.report import species_sizes
from ggp_agents.spaces import SpaceAdapter

iio = pytest.importorskip("imageio.v3")
pytest.importorskip("imageio_ffmpeg")
pytest.importorskip("matplotlib")
pytest.importorskip("PIL")

NO_RENDER_ID = "test_reports/NoRender-v0"


class NoRenderEnv(gym.Env):
    """Four zeros, two actions, five steps: an env that cannot render at all."""

    metadata = {"render_modes": []}

    def __init__(self, render_mode=None):
        self.observation_space = spaces.Box(-1.0, 1.0, (4,), np.float32)
        self.action_space = spaces.Discrete(2)
        self.render_mode = render_mode

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        return np.zeros(4, np.float32), {}

    def step(self, action):
        return np.zeros(4, np.float32), 1.0, False, False, {}


if NO_RENDER_ID not in gym.registry:
    gym.register(NO_RENDER_ID, entry_point=NoRenderEnv, max_episode_steps=5)


# ------------------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    base = tmp_path_factory.mktemp("runs")
    return {
        "neat": train_small(base / "neat", "neat"),
        "cne": train_small(base / "cne", "cne"),
        "norender": train_small(base / "norender", "cne", NO_RENDER_ID, pop_size=4, generations=1, heldout_episodes=0),
    }


MAX_STEPS = 60


def _expected_frames(champion_path: Path, episodes: int, seed: int, max_steps: int) -> list[int]:
    champion = load_champion(champion_path)
    env, adapter = champion.make_env()
    steps = [run_episode(env, adapter, champion.network, seed + e)[1] for e in range(episodes)]
    env.close()
    return [min(s, max_steps) + 1 for s in steps]


@pytest.fixture(scope="module")
def videos(runs, tmp_path_factory):
    out = tmp_path_factory.mktemp("videos")
    paths = {fmt: record(runs["cne"], out / f"play.{fmt}", episodes=2, seed=0, max_steps=MAX_STEPS) for fmt in ("mp4", "gif")}
    return paths, _expected_frames(runs["cne"] / "champion.json", 2, 0, MAX_STEPS)


# ------------------------------------------------------------------------------ record
@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_recorded_video_decodes_with_one_frame_per_step_plus_reset(videos, fmt):
    paths, expected = videos
    frames = iio.imread(paths[fmt], index=None)
    assert frames.ndim == 4 and frames.shape[-1] == 3
    assert frames.shape[0] == sum(expected)
    assert not list(paths[fmt].parent.glob(".*tmp*")), "the temporary file must be gone"


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_recorded_frames_are_not_blank_and_change_over_time(videos, fmt):
    frames = iio.imread(videos[0][fmt], index=None).astype(np.int16)
    assert all(f.std() > 5 for f in frames), "a frame is one flat colour"
    changed = np.abs(np.diff(frames, axis=0)).reshape(len(frames) - 1, -1).max(axis=1) > 30
    assert changed.mean() > 0.9


@pytest.mark.parametrize("fmt", ["mp4", "gif"])
def test_overlay_changes_the_top_left_corner_and_nothing_else(runs, videos, fmt):
    champion = load_champion(runs["cne"])
    env, _ = champion.make_env(render_mode="rgb_array")
    env.reset(seed=0)
    raw = env.render().astype(np.int16)
    env.close()
    frames = iio.imread(videos[0][fmt], index=None).astype(np.int16)
    first = frames[0][: raw.shape[0], : raw.shape[1]]
    corner = (slice(0, 14), slice(0, 60))
    assert np.abs(first[corner] - raw[corner]).mean() > 60, "no label in the top-left corner"
    rest = (slice(raw.shape[0] // 3, None), slice(None))
    assert np.abs(first[rest] - raw[rest]).mean() < 3, "the label must leave the game alone"
    # the label shows the running return, so it differs from frame 0 to frame 10 (same episode)
    strip = (slice(0, 20), slice(0, 250))
    assert np.abs(frames[10][strip] - frames[0][strip]).max() > 100


def test_mp4_frame_rate_is_the_envs_render_fps_by_default(videos):
    assert iio.immeta(videos[0]["mp4"], plugin="FFMPEG")["fps"] == pytest.approx(gym.make("CartPole-v1").metadata["render_fps"])


def test_record_unknown_suffix_is_a_value_error_listing_the_formats(runs, tmp_path):
    with pytest.raises(ValueError, match=r"\.mp4.*\.gif"):
        record(runs["cne"], tmp_path / "play.avi")
    assert not list(tmp_path.iterdir())


def test_record_env_without_rgb_array_is_a_clear_error(runs, tmp_path):
    with pytest.raises(ValueError, match=r"no 'rgb_array' render mode"):
        record(runs["norender"], tmp_path / "play.gif")
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("bad", [{"episodes": 0}, {"max_steps": 0}, {"fps": -1.0}, {"seed": -1}])
def test_record_bad_arguments_are_value_errors(runs, tmp_path, bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        record(runs["cne"], tmp_path / "play.gif", **bad)


def test_gif_above_50_fps_keeps_every_kth_frame(runs, tmp_path):
    path = record(runs["cne"], tmp_path / "fast.gif", fps=100, max_steps=9)  # 10 frames, stride 2
    assert iio.imread(path, index=None).shape[0] == 5


def test_record_champion_whose_env_cannot_be_made_is_a_clear_error(runs, tmp_path):
    data = json.loads((runs["cne"] / "champion.json").read_text())
    data["env_id"] = "ggp/NoSuchGame-v0"
    (tmp_path / "champion.json").write_text(json.dumps(data))
    with pytest.raises(ValueError, match="unknown env id 'ggp/NoSuchGame-v0'"):
        record(tmp_path / "champion.json", tmp_path / "play.gif")


def test_record_missing_champion_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="champion"):
        record(tmp_path / "nothing" / "champion.json", tmp_path / "play.gif")


def test_main_record_writes_champion_mp4_beside_the_champion_and_prints_it(runs, capsys):
    out = runs["cne"] / "champion.mp4"
    assert main_record([str(runs["cne"] / "champion.json"), "--max-steps", "10", "--fps", "10"]) == 0
    assert capsys.readouterr().out.strip() == str(out)
    assert iio.imread(out, index=None).shape[0] == _expected_frames(runs["cne"] / "champion.json", 1, 0, 10)[0]
    assert iio.immeta(out, plugin="FFMPEG")["fps"] == pytest.approx(10.0)


# ------------------------------------------------------------------------------ network graphs
FLAPPY_OBS = ("bird_y", "bird_vy", "pipe1_dx", "pipe1_top", "pipe1_bottom", "pipe2_dx", "pipe2_top", "pipe2_bottom")

# 8 inputs (0-7), outputs 8 (idle) and 9 (flap); hidden 10 split connection 2 (now disabled);
# hidden 11 is fed by 10, so it sits one layer further; connection 7 is disabled too.
HAND_GENOME = {
    "nodes": [[8, 0.5], [9, -0.25], [10, 0.0], [11, 0.3]],
    "connections": [
        [0, 0, 8, 1.5, True],
        [1, 1, 9, -2.0, True],
        [2, 2, 8, 0.7, False],
        [3, 2, 10, 1.0, True],
        [4, 10, 8, 0.7, True],
        [5, 10, 11, -0.4, True],
        [6, 11, 9, 0.9, True],
        [7, 5, 9, 0.2, False],
    ],
}


@pytest.fixture(scope="module")
def hand_champion(tmp_path_factory):
    path = tmp_path_factory.mktemp("hand") / "champion.json"
    env = make_env("ggp/FlappyBird-v0")
    adapter = SpaceAdapter(env.observation_space, env.action_space)
    env.close()
    genome = Genome.from_data(HAND_GENOME)
    save_champion(
        path, algorithm="neat", env_id="ggp/FlappyBird-v0", env_kwargs={}, adapter=adapter,
        network=compile_genome(genome, 8, 2, "neat_sigmoid", "neat_sigmoid"), genome=genome.to_data(),
        fitness=0.0, heldout={"episodes": 0, "mean": None, "std": None, "fitness_key": None}, seed=0, generation=0,
    )
    return path


def test_hand_built_genome_graph_has_exactly_the_expected_nodes(hand_champion):
    g = network_graph(hand_champion)
    nodes = [(n.id, n.kind, n.layer, n.label) for n in g.nodes]
    assert nodes == (
        [(i, "input", 0, FLAPPY_OBS[i]) for i in range(8)]
        + [(BIAS, "bias", 0, "bias"), (10, "hidden", 1, "10"), (11, "hidden", 2, "11"), (8, "output", 3, "idle"), (9, "output", 3, "flap")]
    )
    assert {n.id: n.bias for n in g.nodes if n.kind in ("hidden", "output")} == {10: 0.0, 11: 0.3, 8: 0.5, 9: -0.25}


def test_hand_built_genome_graph_has_enabled_edges_and_bias_edges_only(hand_champion):
    g = network_graph(hand_champion)
    edges = {(e.src, e.dst, e.weight) for e in g.edges}
    assert edges == {
        (0, 8, 1.5), (1, 9, -2.0), (2, 10, 1.0), (10, 8, 0.7), (10, 11, -0.4), (11, 9, 0.9),  # enabled genes
        (BIAS, 8, 0.5), (BIAS, 9, -0.25), (BIAS, 11, 0.3),  # node biases (node 10's is 0)
    }
    assert len(g.edges) == len(edges)
    assert (2, 8) not in {(e.src, e.dst) for e in g.edges} and (5, 9) not in {(e.src, e.dst) for e in g.edges}


def test_genome_graph_without_bias_node_keeps_biases_as_node_attributes():
    g = network_graph(HAND_GENOME, n_inputs=8, n_outputs=2, bias_node=False)
    assert BIAS not in {n.id for n in g.nodes}
    assert {(e.src, e.dst) for e in g.edges} == {(0, 8), (1, 9), (2, 10), (10, 8), (10, 11), (11, 9)}
    assert [n.label for n in g.nodes if n.kind == "input"] == [f"x{i}" for i in range(8)]
    assert [n.label for n in g.nodes if n.kind == "output"] == ["a0", "a1"]
    assert g.node(11).bias == 0.3


def test_genome_graph_leaves_out_hidden_nodes_that_reach_no_output_as_the_compiled_network_does():
    from ggp_agents.reports.drawing import genome_graph

    data = {"nodes": HAND_GENOME["nodes"] + [[12, 0.1], [13, 0.2]],
            "connections": HAND_GENOME["connections"] + [[8, 3, 12, 0.5, True], [9, 13, 12, 0.6, True], [10, 4, 13, 0.7, True]]}
    genome = Genome.from_data(data)
    pruned, full = genome_graph(genome, 8, 2), genome_graph(genome, 8, 2, prune=False)
    hidden = lambda g: sorted(n.id for n in g.nodes if n.kind == "hidden")  # noqa: E731
    assert hidden(pruned) == [10, 11] and hidden(full) == [10, 11, 12, 13]
    assert not {12, 13} & {x for e in pruned.edges for x in (e.src, e.dst)}
    assert {(3, 12), (13, 12), (4, 13)} <= {(e.src, e.dst) for e in full.edges}
    net = compile_genome(genome, 8, 2, "neat_sigmoid", "neat_sigmoid")
    assert len(hidden(pruned)) == net.n_nodes - net.n_outputs


def test_bare_genome_graph_needs_its_sizes():
    with pytest.raises(ValueError, match="n_inputs and n_outputs"):
        network_graph(HAND_GENOME)


def test_compiled_network_graph_has_one_edge_per_nonzero_weight():
    net = Network(
        2, 1,
        (np.array([[0.5, 0.0], [-1.0, 2.0]]), np.array([[0.0], [0.3], [1.0], [-0.5]])),
        (np.array([0.1, 0.0]), np.array([0.0])),
        "tanh", "sigmoid", (("h0", 0), ("h0", 1), ("out", 0)),
    )
    g = network_graph(net)
    assert [(n.id, n.kind, n.layer, n.label) for n in g.nodes] == [
        (0, "input", 0, "x0"), (1, "input", 0, "x1"), (BIAS, "bias", 0, "bias"),
        (2, "hidden", 1, "h0.0"), (3, "hidden", 1, "h0.1"), (4, "output", 2, "a0"),
    ]
    expected = {(0, 2, 0.5), (1, 2, -1.0), (1, 3, 2.0), (1, 4, 0.3), (2, 4, 1.0), (3, 4, -0.5), (BIAS, 2, 0.1)}
    assert {(e.src, e.dst, e.weight) for e in g.edges} == expected


def test_cne_champion_graph_matches_its_weights(runs):
    champion = load_champion(runs["cne"])
    net = champion.network
    g = network_graph(champion)
    nonzero = sum(int(np.count_nonzero(w)) + int(np.count_nonzero(b)) for w, b in zip(net.weights, net.biases))
    assert len(g.edges) == nonzero
    assert [n.label for n in g.nodes if n.kind == "input"] == ["x0", "x1", "x2", "x3"]  # CartPole documents no names
    assert len(g.layers) == len(net.weights) + 1


def test_draw_network_with_matplotlib_writes_a_png(hand_champion, tmp_path):
    path = draw_network(network_graph(hand_champion), tmp_path / "net.png", engine="matplotlib", title="hand-built")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    image = iio.imread(path)
    assert image.shape[0] > 100 and image.shape[1] > 100 and image.std() > 5


def test_draw_network_with_matplotlib_writes_an_svg(hand_champion, tmp_path):
    text = draw_network(network_graph(hand_champion), tmp_path / "net.svg", engine="matplotlib").read_text()
    assert text.lstrip().startswith("<?xml") and "<svg" in text


def test_draw_network_auto_falls_back_to_matplotlib_without_dot(hand_champion, tmp_path, monkeypatch):
    monkeypatch.setattr(drawing.shutil, "which", lambda name: None)
    assert draw_network(network_graph(hand_champion), tmp_path / "net.png").stat().st_size > 1000
    with pytest.raises(FileNotFoundError, match="dot"):
        draw_network(network_graph(hand_champion), tmp_path / "net2.png", engine="dot")


@pytest.mark.skipif(shutil.which("dot") is None, reason="Graphviz's dot is not installed")
def test_draw_network_with_dot_writes_a_png_and_an_svg(hand_champion, tmp_path):
    g = network_graph(hand_champion)
    assert draw_network(g, tmp_path / "net.png", engine="dot").read_bytes()[:4] == b"\x89PNG"
    assert "flap" in draw_network(g, tmp_path / "net.svg", engine="dot").read_text()


def test_dot_text_has_every_node_and_edge(hand_champion):
    g = network_graph(hand_champion)
    text = drawing.to_dot(g)
    drawn = [line for line in text.splitlines() if " -> " in line and "invis" not in line]
    assert len(drawn) == len(g.edges)
    assert all(f'"{name}"' in text for name in FLAPPY_OBS + ("idle", "flap", "bias"))


def test_draw_network_unknown_format_and_engine_are_value_errors(hand_champion, tmp_path):
    g = network_graph(hand_champion)
    with pytest.raises(ValueError, match=r"\.png.*\.svg"):
        draw_network(g, tmp_path / "net.jpg")
    with pytest.raises(ValueError, match="matplotlib"):
        draw_network(g, tmp_path / "net.png", engine="pillow")


# ------------------------------------------------------------------------------ reports
class _Refs(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.refs: list[tuple[str, str, str]] = []

    def handle_starttag(self, tag, attrs):
        for name, value in attrs:
            if name in ("src", "href", "poster", "data"):
                self.refs.append((tag, name, value or ""))


def _md_table(md: str) -> dict[str, str]:
    return {m.group(1): m.group(2) for m in re.finditer(r"^\| (.+?) \| (.+) \|$", md, re.MULTILINE)}


@pytest.fixture(scope="module")
def neat_report(runs):
    return write_report(runs["neat"], video_max_steps=40)


def test_report_writes_both_files_inside_the_run_dir(runs, neat_report):
    html_path, md_path = neat_report
    assert html_path == runs["neat"] / "report.html" and md_path == runs["neat"] / "report.md"
    assert html_path.stat().st_size > 10_000 and md_path.stat().st_size > 200


def test_report_md_references_only_images_that_exist(runs, neat_report):
    md = neat_report[1].read_text()
    images = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)
    assert {Path(p).name for p in images} == {"fitness.png", "species.png", "network_size.png", "network.png", "champion.gif"}
    for p in images:
        assert (runs["neat"] / p).is_file() and (runs["neat"] / p).stat().st_size > 0
    gif = iio.imread(runs["neat"] / "report_files" / "champion.gif", index=None)
    assert 2 <= gif.shape[0] <= 41  # one episode, at most video_max_steps + 1 frames


def test_report_html_is_self_contained(neat_report):
    parser = _Refs()
    parser.feed(neat_report[0].read_text())
    imgs = [value for tag, _, value in parser.refs if tag == "img"]
    assert len(imgs) == 5
    assert all(value.startswith(("data:image/png;base64,", "data:image/gif;base64,")) for _, _, value in parser.refs)


def test_report_summary_holds_the_runs_numbers(runs, neat_report):
    summary = json.loads((runs["neat"] / "summary.json").read_text())
    heldout = json.loads((runs["neat"] / "champion.json").read_text())["heldout"]
    table = _md_table(neat_report[1].read_text())
    assert table["Environment"] == "CartPole-v1"
    assert table["Algorithm"] == "NEAT"
    assert table["Generations"] == str(summary["generations"])
    assert table["Evaluations"] == f"{summary['evaluations']:,}"
    assert table["Env steps"] == f"{summary['env_steps']:,}"
    assert table["Best training fitness"] == format(summary["fitness"], ".6g")
    assert table["Held-out fitness"].startswith(f"{format(heldout['mean'], '.6g')} ± {format(heldout['std'], '.6g')}")
    assert "over 3 fresh seeds" in table["Held-out fitness"]
    page = neat_report[0].read_text()
    assert f"<td>Evaluations</td><td>{summary['evaluations']:,}</td>" in page


def test_cne_report_recomputes_heldout_identically_and_has_no_species(runs):
    html_path, md_path = write_report(runs["cne"], heldout_episodes=3, video=False)
    md = md_path.read_text()
    heldout = json.loads((runs["cne"] / "champion.json").read_text())["heldout"]
    row = _md_table(md)["Held-out fitness"]
    assert row.startswith(f"{format(heldout['mean'], '.6g')} ± {format(heldout['std'], '.6g')}")
    assert "measured for this report" in row
    assert "species.png" not in md and "champion.gif" not in md and "network.png" in md


def test_report_plots_stacked_species_when_the_log_has_species_sizes(runs, tmp_path):
    run = shutil.copytree(runs["neat"], tmp_path / "run")
    rows = [json.loads(line) for line in (run / "log.jsonl").read_text().splitlines()]
    for r in rows:
        r["species_sizes"] = {"1": 12, "2": 8} if r["generation"] > 1 else {"1": 20}
    (run / "log.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    ids, sizes = species_sizes(rows)
    assert ids == ["1", "2"] and sizes.tolist() == [[20, 0]] + [[12, 8]] * (len(rows) - 1)
    _, md_path = write_report(run, video=False)
    assert "Genomes per species, stacked." in md_path.read_text()
    assert "Dashed: the compatibility threshold" in md_path.read_text()  # logged by NEAT runs, drawn on a second axis


def test_report_of_an_env_without_rgb_array_says_there_is_no_video(runs):
    _, md_path = write_report(runs["norender"])
    assert "no rgb_array render mode" in md_path.read_text()


def test_main_report_prints_both_paths(runs, capsys):
    assert main_report([str(runs["cne"]), "--no-video"]) == 0
    assert capsys.readouterr().out.split() == [str(runs["cne"] / "report.html"), str(runs["cne"] / "report.md")]


def test_report_missing_run_dir_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="run directory not found"):
        write_report(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FileNotFoundError, match="config.json"):
        write_report(tmp_path / "empty")


def test_report_corrupt_config_is_a_value_error(runs, tmp_path):
    run = shutil.copytree(runs["cne"], tmp_path / "run")
    (run / "config.json").write_text('{"format": "ggp-run", "format_ver')
    with pytest.raises(ValueError, match=r"config\.json.*corrupt"):
        write_report(run)
    (run / "config.json").write_text('{"format": "something-else", "format_version": 1}')
    with pytest.raises(ValueError, match="not a ggp run config"):
        write_report(run)


def test_report_corrupt_log_is_a_value_error_naming_the_line(runs, tmp_path):
    run = shutil.copytree(runs["cne"], tmp_path / "run")
    lines = (run / "log.jsonl").read_text().splitlines()
    (run / "log.jsonl").write_text(lines[0] + "\n" + lines[1][:20] + "\n")
    with pytest.raises(ValueError, match="line 2"):
        write_report(run)
    (run / "log.jsonl").unlink()
    with pytest.raises(FileNotFoundError, match="log"):
        write_report(run)


def test_report_bad_heldout_episodes_is_a_value_error(runs):
    with pytest.raises(ValueError, match="heldout_episodes"):
        write_report(runs["cne"], heldout_episodes=0)


def test_importing_reports_does_not_import_matplotlib_or_imageio():
    code = "import sys, ggp_agents.reports; print(sorted(m for m in ('matplotlib', 'imageio', 'PIL') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"
