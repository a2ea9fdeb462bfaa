"""Batched evaluation of recorded NEAT generations on Flappy Bird: the figure to tune the backend by.

    python benchmarks/batched_replay.py                       # record (once) and replay both stages
    python benchmarks/batched_replay.py --stage late --repeats 1

The first run trains our default NEAT on ``ggp/FlappyBird-v0`` (population 150, 3 episodes, seed
0) for 125 generations and records two stages of it in a JSON file (default: in the system's
temporary directory): generations 0-7 (the start: 450 short episodes per generation) and
generations 100-124 (late: the threshold is near, a few champions play thousands of steps).
Every run then replays those generations' networks and seeds through
:class:`ggp_agents.evaluation.batched.BatchedBackend` and prints env steps per second (network included,
not its build from the genome), the best of ``--repeats``; it checks that every fitness and step
count equals the recorded one. The same work every time, so two versions of the code can be
compared run against run (alternate them: the machine's speed drifts).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.batched import BatchedBackend  # noqa: E402
from ggp_agents.neat import NEAT, NEATConfig  # noqa: E402
from ggp_agents.network import Network  # noqa: E402
from ggp_agents.training import generation_seeds  # noqa: E402

ENV_ID = "ggp/FlappyBird-v0"
STAGES = {"early": range(0, 8), "late": range(100, 125)}
VERSION = 1


def record(path: Path) -> None:
    backend = BatchedBackend(EnvTask(ENV_ID))
    strategy = NEAT(NEATConfig(pop_size=150), backend.adapter.n_inputs, backend.adapter.n_outputs, seed=0)
    wanted = {g for stage in STAGES.values() for g in stage}
    generations = {}
    for g in range(max(wanted) + 1):
        networks = [strategy.network(c) for c in strategy.ask()]
        seeds = generation_seeds(0, strategy.generation, 3)
        result = backend.evaluate(networks, seeds)
        strategy.tell(result.fitnesses)
        if g in wanted:
            generations[str(g)] = {"seeds": seeds, "networks": [n.to_dict() for n in networks],
                                   "fitnesses": result.fitnesses.tolist(), "steps": result.steps}
    backend.close()
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text(json.dumps({"version": VERSION, "env_id": ENV_ID, "generations": generations}), encoding="utf-8")
    os.replace(tmp, path)


def recording(path: Path) -> dict:
    """The recorded generations in ``path``, recorded first if the file is missing or of another version."""
    data = json.loads(path.read_text(encoding="utf-8")) if path.is_file() else None
    if data is None or data.get("version") != VERSION:
        print(f"recording generations to {path} (about a minute, once)", file=sys.stderr, flush=True)
        record(path)
        data = json.loads(path.read_text(encoding="utf-8"))
    return data


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--stage", choices=[*STAGES, "both"], default="both")
    parser.add_argument("--repeats", type=int, default=3, help="replays of each stage; the best is shown (default 3)")
    parser.add_argument("--file", type=Path, default=Path(tempfile.gettempdir()) / "ggp-batched-replay.json",
                        help="the recorded generations (made on first use)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    data = recording(args.file)
    backend = BatchedBackend(EnvTask(ENV_ID))
    for stage in STAGES if args.stage == "both" else [args.stage]:
        gens = [data["generations"][str(g)] for g in STAGES[stage]]
        gens = [(g["seeds"], [Network.from_dict(d) for d in g["networks"]], g) for g in gens]
        best = float("inf")
        for _ in range(args.repeats):
            start, steps = time.perf_counter(), 0
            for seeds, networks, g in gens:
                result = backend.evaluate(networks, seeds)
                steps += result.steps
                if result.fitnesses.tolist() != g["fitnesses"] or result.steps != g["steps"]:
                    raise SystemExit(f"{stage}: the replay does not give the recorded fitnesses: the backend changed results")
            best = min(best, time.perf_counter() - start)
        first, last = STAGES[stage][0], STAGES[stage][-1]
        print(f"{stage} (generations {first}-{last}): {steps:,} steps in {best:.3f} s -> {steps / best:,.0f} steps/s")
    backend.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
