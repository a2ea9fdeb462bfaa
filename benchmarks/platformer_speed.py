"""Platformer speed, old code against new, side by side: env steps/s alone and during NEAT training.

    python benchmarks/platformer_speed.py                        # baseline: main's commit 69cef89
    python benchmarks/platformer_speed.py --baseline HEAD~3 --generations 5 --repeats 3
    python benchmarks/platformer_speed.py --backend serial --backend batched --backend process

The baseline commit is checked out in a temporary ``git worktree`` (removed at the end); every
measurement runs in a fresh subprocess with ``PYTHONPATH`` set to the tree it measures, old and
new interleaved within each repeat, so a busy spell of the machine hits both. Each figure is the
median of ``--repeats``.

- **env**: ``gym.make("ggp/Platformer-v0")`` (its default wrappers, no checker, as
  ``ggp_agents.envs.make_env`` makes it) stepped with ``--steps`` uniformly random actions drawn
  beforehand, resets included (as ``benchmarks/envs.py``).
- **train BACKEND**: ``ggp_agents.train("ggp/Platformer-v0", "neat", generations=G, seed=0,
  backend=BACKEND)`` with the default config; env+network steps/s is the log's env steps over
  its elapsed seconds at the last generation (ask, compile, evaluate, tell, checkpoints; the
  held-out run after the loop is left out). ``process`` uses ``--workers`` workers.

The table gives each run's median steps/s for both trees, new / old, and new / old serial (the
issue's "today": training on the serial backend), each ratio the median of the ratios measured
within one repeat. The last line says whether every run's per-generation
fitnesses (best and mean) were identical across trees and backends (same seed, same result).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
DEFAULT_BASELINE = "69cef89"  # main's HEAD before issue 13's speed work


# ------------------------------------------------------------------------------ the child
def child(what: str, steps: int, generations: int, workers: int) -> dict:
    """One measurement in this process (run with PYTHONPATH set to the tree measured)."""
    os.environ.setdefault("SDL_VIDEODRIVER", "dummy")
    os.environ.setdefault("SDL_AUDIODRIVER", "dummy")

    import ggp_envs

    where = str(Path(ggp_envs.__file__).resolve().parent.parent)
    if what == "env":
        from envs import steps_per_second  # benchmarks/envs.py: its random-action loop, on the tree measured

        return {"steps_per_s": steps_per_second("ggp/Platformer-v0", {"disable_env_checker": True}, steps, 0), "tree": where}
    import ggp_agents

    backend = what.split(":", 1)[1]
    with tempfile.TemporaryDirectory() as tmp:
        ggp_agents.train("ggp/Platformer-v0", "neat", generations=generations, seed=0, backend=backend,
                         workers=workers if backend == "process" else None, out=Path(tmp) / "run")
        log = [json.loads(line) for line in (Path(tmp) / "run" / "log.jsonl").read_text().splitlines()]
    env_steps = sum(row["env_steps"] for row in log)
    return {
        "steps_per_s": env_steps / log[-1]["elapsed"],
        "env_steps": env_steps,
        "fitness": [(row["best"], row["mean"]) for row in log],
        "tree": where,
    }


def run_child(tree: Path, what: str, args) -> dict:
    env = dict(os.environ, PYTHONPATH=str(tree), SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
    cmd = [sys.executable, str(HERE / "platformer_speed.py"), "--child", what, "--steps", str(args.steps),
           "--generations", str(args.generations), "--workers", str(args.workers)]
    out = subprocess.run(cmd, env=env, cwd=tempfile.gettempdir(), capture_output=True, text=True, check=True)
    result = json.loads(out.stdout.strip().splitlines()[-1])
    if Path(result["tree"]) != tree.resolve():
        raise RuntimeError(f"measured {result['tree']}, not {tree}: is ggp installed non-editable over PYTHONPATH?")
    return result


# ----------------------------------------------------------------------------- the parent
def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--baseline", default=DEFAULT_BASELINE, help="git commit of the old code (default %(default)s)")
    parser.add_argument("--backend", action="append", choices=["serial", "batched", "process"],
                        help="training backends to measure (repeatable; default: serial, batched, process)")
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--steps", type=int, default=50_000, help="random env steps per env measurement")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--workers", type=int, default=2, help="workers of the process backend")
    parser.add_argument("--child", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(child(args.child, args.steps, args.generations, args.workers)))
        return
    backends = args.backend or ["serial", "batched", "process"]
    runs = ["env"] + [f"train:{b}" for b in backends]
    old_dir = Path(tempfile.mkdtemp(prefix="platformer-baseline-")) / "tree"
    subprocess.run(["git", "-C", str(REPO), "worktree", "add", "--detach", str(old_dir), args.baseline],
                   check=True, capture_output=True)
    trees = {"old": old_dir, "new": REPO}
    results = {(tree, run): [] for tree in trees for run in runs}
    try:
        for r in range(args.repeats):
            for run in runs:
                for tree in (("old", "new") if r % 2 == 0 else ("new", "old")):
                    results[tree, run].append(run_child(trees[tree], run, args))
                    print(f"repeat {r + 1}: {tree} {run}: {results[tree, run][-1]['steps_per_s']:,.0f} steps/s", flush=True)
    finally:
        subprocess.run(["git", "-C", str(REPO), "worktree", "remove", "--force", str(old_dir)], capture_output=True)

    med = {key: statistics.median(x["steps_per_s"] for x in xs) for key, xs in results.items()}

    def paired(run: str, base: str) -> float:
        """The median over repeats of new ``run`` / old ``base`` measured in the same repeat."""
        return statistics.median(n["steps_per_s"] / o["steps_per_s"] for n, o in zip(results["new", run], results["old", base]))

    print(f"\nbaseline {args.baseline} vs the working tree; median of {args.repeats}; {args.generations} generations "
          f"of NEAT (default config, seed 0); env: {args.steps:,} random steps; process: {args.workers} workers; "
          "ratios: the median of the ratios within each repeat\n")
    print("| run | old steps/s | new steps/s | new / old | new / old serial training |")
    print("|---|---:|---:|---:|---:|")
    for run in runs:
        name = "env alone" if run == "env" else f"training, {run.split(':')[1]}"
        vs_today = f"{paired(run, 'train:serial'):.2f}x" if "train:serial" in runs and run != "env" else ""
        print(f"| {name} | {med['old', run]:,.0f} | {med['new', run]:,.0f} | {paired(run, run):.2f}x | {vs_today} |")
    fitness = {json.dumps(x["fitness"]) for (tree, run), xs in results.items() if run != "env" for x in xs}
    print(f"\nper-generation fitnesses identical across trees, backends and repeats: {'yes' if len(fitness) == 1 else 'NO'}")


if __name__ == "__main__":
    main()
