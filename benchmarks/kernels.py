"""The compiled kernels (ggp_envs.compiled): their compile time on a fresh machine, and what they give.

    python benchmarks/kernels.py                  # compile time, then replays with the kernels on and off
    python benchmarks/kernels.py --repeats 1 --skip-compile

1. **Compile time.** A fresh process with an empty numba cache (``NUMBA_CACHE_DIR`` set to a new
   temporary directory, as on a fresh clone) evaluates one Flappy Bird generation with the batched
   backend; then a second process with that cache does it again; then one with ``GGP_NUMBA=0``.
   ``BatchedBackend`` loads its kernels when it is made, so the setup time holds them: compiling
   every kernel the batched backend uses in the first process, loading them from the cache in the
   second.
2. **Speed.** ``benchmarks/batched_replay.py`` (the recorded NEAT generations 0-7 and 100-124 of
   seed 0, every fitness checked against the recorded one) with ``GGP_NUMBA=0`` (the numpy code)
   and with the kernels, alternately, ``--repeats`` times each; the best of each is printed.
"""

from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent

ONE_GENERATION = """
import time
start = time.perf_counter()
from ggp_agents.evaluation import EnvTask
from ggp_agents.evaluation.batched import BatchedBackend
from ggp_agents.neat import NEAT, NEATConfig
backend = BatchedBackend(EnvTask("ggp/FlappyBird-v0"))
strategy = NEAT(NEATConfig(pop_size=150), backend.adapter.n_inputs, backend.adapter.n_outputs, seed=0)
ready = time.perf_counter()
backend.evaluate([strategy.network(c) for c in strategy.ask()], [1, 2, 3])
print(f"{ready - start:.3f} {time.perf_counter() - ready:.3f}")
"""


def run(code_or_args: list[str], **env) -> str:
    environ = {**os.environ, "SDL_VIDEODRIVER": "dummy", "SDL_AUDIODRIVER": "dummy", **env}
    return subprocess.run([sys.executable, *code_or_args], env=environ, check=True, capture_output=True, text=True).stdout


def compile_time() -> None:
    with tempfile.TemporaryDirectory() as cache:
        for label in ("fresh cache (compiles)", "warm cache (loads)"):
            imports, first = map(float, run(["-c", ONE_GENERATION], NUMBA_CACHE_DIR=cache).split())
            print(f"{label}: imports and setup {imports:.2f} s, first generation {first:.2f} s", flush=True)
    imports, first = map(float, run(["-c", ONE_GENERATION], GGP_NUMBA="0").split())
    print(f"numpy code (GGP_NUMBA=0): imports and setup {imports:.2f} s, first generation {first:.2f} s", flush=True)


def speed(repeats: int) -> None:
    best: dict[tuple[str, str], float] = {}
    for _ in range(repeats):
        for label, flag in (("numpy", "0"), ("compiled", "1")):
            out = run([str(HERE / "batched_replay.py"), "--repeats", "1"], GGP_NUMBA=flag)
            for stage, rate in re.findall(r"^(\w+) \(.*-> ([\d,]+) steps/s$", out, flags=re.M):
                key = (stage, label)
                best[key] = max(best.get(key, 0.0), float(rate.replace(",", "")))
    for stage in dict.fromkeys(s for s, _ in best):
        n, c = best[(stage, "numpy")], best[(stage, "compiled")]
        print(f"{stage}: numpy {n:,.0f} steps/s, compiled {c:,.0f} steps/s ({c / n:.2f}x)")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=3, help="replays of each code, alternately; the best is shown (default 3)")
    parser.add_argument("--skip-compile", action="store_true", help="leave out the compile-time measurement")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    start = time.perf_counter()
    if not args.skip_compile:
        compile_time()
    speed(args.repeats)
    print(f"({time.perf_counter() - start:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
