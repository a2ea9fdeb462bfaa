"""The progress bar of ``train(progress=True)`` (tqdm): generation, best and mean fitness, species,
evaluations per second and the time left."""

from __future__ import annotations

from ggp_agents.training.config import TrainConfig

__all__ = ["progress_bar"]


class _Progress:
    """A tqdm bar: generation, best and mean fitness, species, evaluations per second."""

    def __init__(self, cfg: TrainConfig, start: int):
        from tqdm.auto import tqdm

        self.bar = tqdm(total=cfg.generations, initial=start, unit="gen", dynamic_ncols=True, leave=True)
        self.cfg = cfg

    def update(self, row: dict, elapsed: float) -> None:
        post = {"best": f"{row['best']:.4g}", "mean": f"{row['mean']:.4g}", "evals/s": f"{row['evals_per_s'] or 0:.0f}"}
        if row["species"] is not None:
            post["species"] = row["species"]
        if self.cfg.time_limit is not None:
            post["left"] = f"{max(0.0, self.cfg.time_limit - elapsed):.0f}s"
        self.bar.set_postfix(post, refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def progress_bar(cfg: TrainConfig, enabled: bool, start: int):
    if not enabled:
        return None
    try:
        return _Progress(cfg, start)
    except ImportError:  # tqdm is a dependency; without it, train quietly
        return None
