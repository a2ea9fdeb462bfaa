"""Train the champions ggp ships, at fixed seeds, and write them into ``ggp_agents/champions/``.

    python benchmarks/ship_champions.py                      # every game
    python benchmarks/ship_champions.py --names snake pong   # some of them
    python benchmarks/ship_champions.py --check              # re-evaluate the shipped ones, train nothing

For each name in :data:`SHIPS`: one NEAT run with the default configuration, ``train(env_id,
"neat", seed=SEED, generations=CAP)``, stopping at the env's ``reward_threshold`` once the
champion chosen on validation seeds also reaches it on fresh confirmation seeds (or after ``CAP``
generations). Only the stop settings are ours, so the run is the one ``ggp train ENV_ID --seed
SEED --generations CAP`` makes, and the same on every machine and backend. The run's champion is
then played on the run's 20 held-out seeds (``heldout_seeds(SEED, 20)``: never a training,
validation or confirmation seed), each episode's fitness (the return) and ``info["score"]`` kept.

Written, each to a temporary name and renamed:

- ``ggp_agents/champions/<name>.json``: the run's ``champion.json`` as it is (format 2);
- ``ggp_agents/champions/index.json``: per name the env id, the seed, the command, the generations
  trained and the held-out figures (seeds, fitness per episode, mean, mean score). The test
  ``tests/agents/test_shipped_champions.py`` replays every champion on those seeds and asserts
  the same figures, exactly (evaluation is deterministic).
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
os.environ.setdefault("SDL_AUDIODRIVER", "dummy")
os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

from ggp_agents import load_champion, train  # noqa: E402
from ggp_agents.champions import CHAMPIONS_DIR, heldout_figures, read_index, write_index  # noqa: E402

SEED = 0  #: the seed of every shipped run
HELDOUT = 20  #: held-out episodes each shipped champion is documented on

#: name -> (env id, generation cap). The caps are far above what the easy games need; the
#: platformer's keeps the run to ~10 minutes on two cores.
SHIPS = {
    "flappy_bird": ("ggp/FlappyBird-v0", 300),
    "pong": ("ggp/Pong-v0", 100),
    "snake": ("ggp/Snake-v0", 100),
    "platformer": ("ggp/Platformer-v0", 40),
}


def command(env_id: str, cap: int) -> str:
    """The ``ggp train`` command that makes the same run."""
    return f"ggp train {env_id} --seed {SEED} --generations {cap} --heldout-episodes {HELDOUT}"


def ship(name: str, work: Path) -> dict:
    """Train ``name``'s champion, copy it into the package, and return its index entry."""
    env_id, cap = SHIPS[name]
    start = time.perf_counter()
    result = train(env_id, "neat", seed=SEED, generations=cap, heldout_episodes=HELDOUT, out=work / name, progress=False)
    wall = time.perf_counter() - start
    champion = load_champion(work / name / "champion.json")
    figures = heldout_figures(champion, SEED, HELDOUT)
    if figures["mean"] != result.heldout_mean:  # the trainer's own held-out figure, replayed
        raise RuntimeError(f"{name}: held-out mean {figures['mean']} differs from the run's {result.heldout_mean}")
    target = CHAMPIONS_DIR / f"{name}.json"
    tmp = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    shutil.copyfile(work / name / "champion.json", tmp)
    os.replace(tmp, target)
    entry = {
        "file": target.name,
        "env_id": env_id,
        "algorithm": "neat",
        "seed": SEED,
        "command": command(env_id, cap),
        "generations": result.generations,
        "stopped_by": result.stopped_by,
        "reward_threshold": result.threshold,
        "solved": result.solved,
        "heldout": figures,
    }
    print(f"{name}: {env_id}, {result.generations} generations ({result.stopped_by}) in {wall:.0f} s; held-out mean "
          f"{figures['mean']:.2f} (score {figures['mean_score']:.2f}) over {HELDOUT} episodes; "
          f"{target.stat().st_size / 1024:.1f} KB", flush=True)
    return entry


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--names", nargs="+", choices=tuple(SHIPS), default=list(SHIPS), help="which champions (default: all)")
    parser.add_argument("--check", action="store_true", help="re-evaluate the shipped champions against index.json, train nothing")
    args = parser.parse_args(argv)
    if args.check:
        index = read_index()
        bad = 0
        for name in args.names:
            entry = index["champions"][name]
            got = heldout_figures(load_champion(CHAMPIONS_DIR / entry["file"]), entry["seed"], len(entry["heldout"]["seeds"]))
            same = got == entry["heldout"]
            bad += not same
            print(f"{name}: held-out mean {got['mean']:.2f} {'as documented' if same else 'DIFFERS from ' + str(entry['heldout']['mean'])}")
        return 1 if bad else 0
    with tempfile.TemporaryDirectory() as tmp:
        for name in args.names:
            entry = ship(name, Path(tmp))
            index = read_index()  # read again: another run of this script may have shipped other names meanwhile
            index["champions"][name] = entry
            write_index(index)  # after each, so a later failure keeps the earlier ones
    return 0


if __name__ == "__main__":
    sys.exit(main())
