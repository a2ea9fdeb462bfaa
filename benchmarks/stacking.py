"""A generation's networks on their way to the workers and into one batch: pickled one by one or packed, stacked per shape or packed.

    python benchmarks/stacking.py                 # the recorded generations of benchmarks/batched_replay.py
    python benchmarks/stacking.py --repeats 9

Every generation a process or Ray worker receives its chunk of the networks, and every batched
evaluation stacks its networks into one :class:`~ggp_agents.network.NetworkBatch`. Over the Flappy Bird
generations that ``benchmarks/batched_replay.py`` records (0-7, the start, and 100-124, late; it records
them first if its file is missing), this prints per stage the milliseconds a generation of 150 networks
takes, the best of ``--repeats``:

- **to a worker**: pickled one network at a time (``Network.__reduce__``, what the workers were sent
  before) against packed (:func:`ggp_agents.network.wire.pack`, then pickled), dumped in the main
  process and loaded (and unpacked) in the worker;
- **stacking**: one placement per network shape (``NetworkBatch(networks)``) against :func:`stack`
  (packed, then every value placed at once), and against stacking a chunk that came packed.

It checks that the packed networks and the two batches hold the same arrays, or exits 1.
"""

from __future__ import annotations

import argparse
import pickle
import sys
import tempfile
import timeit
from pathlib import Path

import numpy as np
from batched_replay import STAGES, recording  # noqa: E402  (benchmarks/ is on sys.path when run as a script)

from ggp_agents.network import Network, NetworkBatch, stack
from ggp_agents.network.wire import pack, unpack


def best_ms(fn, repeats: int, number: int = 10) -> float:
    return min(timeit.repeat(fn, number=number, repeat=repeats)) / number * 1e3


def same_batch(a: NetworkBatch, b: NetworkBatch) -> bool:
    arrays = lambda x: x.weights + x.biases + (x.recurrent or [])  # noqa: E731
    return a.sizes == b.sizes and all(np.array_equal(u, v) for u, v in zip(arrays(a), arrays(b), strict=True))


def same_networks(nets: list, back: list) -> bool:
    arrays = lambda n: n.weights + n.biases + n.recurrent  # noqa: E731
    return len(nets) == len(back) and all(
        all(np.array_equal(u, v) for u, v in zip(arrays(n), arrays(m), strict=True)) for n, m in zip(nets, back))


def figures(nets: list, repeats: int) -> list[float]:
    """Milliseconds: pickled one by one (dump + load), packed (dump + load + unpack), stacked per shape, stacked, a packed chunk stacked."""
    one_by_one, packed, chunk = pickle.dumps(nets), pickle.dumps(pack(nets)), pack(nets)
    return [
        best_ms(lambda: pickle.dumps(nets), repeats) + best_ms(lambda: pickle.loads(one_by_one), repeats),
        best_ms(lambda: pickle.dumps(pack(nets)), repeats) + best_ms(lambda: unpack(pickle.loads(packed)), repeats),
        best_ms(lambda: NetworkBatch(nets), repeats),
        best_ms(lambda: stack(nets), repeats),
        best_ms(lambda: stack(chunk), repeats),
    ]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0], formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--repeats", type=int, default=5, help="timings per figure; the best is shown (default 5)")
    parser.add_argument("--file", type=Path, default=Path(tempfile.gettempdir()) / "ggp-batched-replay.json",
                        help="batched_replay.py's recording (made if missing)")
    args = parser.parse_args(argv)
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    generations = recording(args.file)["generations"]
    print(f"`python benchmarks/stacking.py{''.join(' ' + a for a in (sys.argv[1:] if argv is None else argv))}`: "
          f"ms per generation of 150 networks, best of {args.repeats}")
    print()
    print("| stage | shapes | pickled one by one: dump + load | packed: dump + load + unpack | x "
          "| stacked per shape | stack (packed) | x | stack of a packed chunk |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    ok = True
    for stage, gens in STAGES.items():
        totals = np.zeros(5)
        shapes = []
        for g in gens:
            nets = [Network.from_dict(n) for n in generations[str(g)]["networks"]]
            shapes.append(len({(tuple(w.shape for w in n.weights), bool(n.recurrent)) for n in nets}))
            ok &= same_networks(nets, unpack(pickle.loads(pickle.dumps(pack(nets))))) and same_batch(NetworkBatch(nets), stack(nets))
            totals += figures(nets, args.repeats)
        t = totals / len(gens)
        print(f"| {stage} (generations {gens.start}-{gens.stop - 1}) | {min(shapes)}-{max(shapes)} | {t[0]:.2f} | {t[1]:.2f} | "
              f"{t[0] / t[1]:.1f}x | {t[2]:.2f} | {t[3]:.2f} | {t[2] / t[3]:.1f}x | {t[4]:.2f} |", flush=True)
    print()
    print(f"packed networks and both batches identical to the originals: {'yes' if ok else 'NO'}")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
