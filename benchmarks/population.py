"""A run's population beside its champion: every genome of the newest checkpoint played on fresh seeds.

    python benchmarks/population.py RUN_DIR                                 # 20 episodes per genome
    python benchmarks/population.py RUN_DIR --env-arg level=2 --fitness-key flag --episodes 20 --workers 2

Is a run held back by what its population can do, or by which genome it names champion? This reads the
newest intact checkpoint of ``RUN_DIR`` (the state after its last complete generation), asks the strategy
for the next generation (elites, and children of the breeders) and plays every genome on ``--episodes``
seeds no run uses for anything (from 7000 on: training seeds come from each run's own stream, validation,
confirmation and held-out seeds from theirs), then plays the run's champion on the same seeds. It prints
the best genomes' means, a histogram of all of them and the champion's mean. ``--fitness-key flag`` on a
platformer gives each genome's flag rate (``info["flag"]`` at the end of an episode); ``--env-arg`` overrides
the run's env arguments (``--env-arg stall_steps=null`` for whole episodes of a run trained with cuts).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

import numpy as np  # noqa: E402

from ggp_agents.champion import load_champion  # noqa: E402
from ggp_agents.cli import parse_env_args  # noqa: E402
from ggp_agents.envs import resolve  # noqa: E402
from ggp_agents.evaluation import EnvTask  # noqa: E402
from ggp_agents.evaluation.backends import make_backend  # noqa: E402
from ggp_agents.training.config import ALGORITHMS, algorithm_config  # noqa: E402
from ggp_agents.training.init_from import read_source  # noqa: E402

FIRST_SEED = 7000  # seeds no run draws (see the module docstring)
BINS = (0.0, 0.05, 0.25, 0.5, 0.75, 0.9, 1.0)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--episodes", type=int, default=20, help="seeds per genome (default 20)")
    parser.add_argument("--env-arg", action="append", default=[], metavar="KEY=VALUE",
                        help="override one of the run's env arguments (JSON values; null drops the argument)")
    parser.add_argument("--fitness-key", default=None, help="score an episode by info[KEY] at its end instead of its return")
    parser.add_argument("--workers", type=int, default=1, help="process workers (default 1)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error("--episodes must be at least 1")
    source = read_source(args.run_dir)
    env_kwargs = dict(source.env_kwargs)
    try:
        overrides = parse_env_args(args.env_arg)
    except ValueError as e:
        parser.error(str(e))
    for key, value in overrides.items():
        if value is None:
            env_kwargs.pop(key, None)
        else:
            env_kwargs[key] = value
    cfg = algorithm_config(source.algorithm, source.algorithm_config)
    strategy = ALGORITHMS[source.algorithm][0](cfg, source.strategy["n_inputs"], source.strategy["n_outputs"], seed=0)
    strategy.load_state_dict(source.strategy)
    networks = [strategy.network(c) for c in strategy.ask()]
    champion = load_champion(args.run_dir)
    task = EnvTask(resolve(source.env_id, env_kwargs, None), fitness_key=args.fitness_key, output_activation=cfg.output_activation)
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    backend = make_backend("process", task, workers=args.workers)
    try:
        scores = np.asarray(backend.evaluate(networks + [champion.network], seeds).fitnesses, dtype=np.float64)
    finally:
        backend.close()
    population, champion_score = scores[:-1], float(scores[-1])
    best = np.sort(population)[::-1]
    counts, _ = np.histogram(population, bins=BINS) if args.fitness_key == "flag" else np.histogram(population, bins=6)
    print(f"{args.run_dir}: generation {source.generation + 1}'s {len(networks)} genomes ({source.env_id}, {env_kwargs}), "
          f"each on seeds {seeds[0]}-{seeds[-1]}, scored by {args.fitness_key or 'the return'}")
    print("best 10: " + ", ".join(f"{v:.3g}" for v in best[:10]))
    if args.fitness_key == "flag":
        print("genomes per flag rate: " + ", ".join(f"[{lo:.0%}, {hi:.0%}{']' if hi == 1.0 else ')'} {n}"
                                                     for lo, hi, n in zip(BINS, BINS[1:], counts.tolist())))
    else:
        print(f"genomes per score bin: {counts.tolist()}")
    print(f"the run's champion (generation {champion.data.get('generation')}): {champion_score:.3g}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
