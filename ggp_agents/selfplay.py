"""Self-play: evolve players of a two-player game against earlier champions and the computer.

``train("ggp/pong_v0", "neat")`` (any two-player id in PettingZoo's registry that self-play knows,
see :data:`SELFPLAY_IDS`) evolves one network that plays either paddle: the observation is
mirrored for the right paddle, so the same policy serves both sides. The trainer asks and tells
as for any env; only the evaluator differs, :class:`SelfPlayBackend`:

**Matches.** A match is a game of Pong from ``reset(seed=s)`` up to ``target_score`` points
(short: 3 by default; the env argument ``target_score`` sets it) or ``max_cycles`` frames. It
is played on the game's own rules object (:class:`ggp_envs.pong.rules.PongRules`, the one
``ggp_envs.pong_v0`` and ``ggp/Pong-v0`` wrap, seeded as they seed it), so a match is exactly a
match of ``pong_v0.parallel_env`` (or, against the computer on the right, an episode of
``ggp/Pong-v0``) with the same seed and the same actions.

**Schedule** (:func:`match_schedule`). For each of the generation's K seeds (the trainer's
``generation_seeds``), every candidate plays

* the built-in :class:`~ggp_envs.pong.rules.ComputerPaddle` (the default skill of
  ``ggp/Pong-v0``: speed 3.5, reaction 3, error 0.5) once as ``paddle_0`` and once as
  ``paddle_1``;
* ``opponents`` members of the hall of fame (fewer while it is smaller), drawn without
  replacement by a generator seeded from the generation's seeds, each once from either side.

Every candidate of a generation plays the same matches: same serves, same opponents, same sides.

**Fitness** is the point difference (points won minus points lost, in ``[-target_score,
target_score]``), averaged: ``computer_weight * mean over the computer matches + (1 -
computer_weight) * mean over the hall-of-fame matches`` (the computer matches alone while the
hall of fame is empty). It is zero-sum: a network against itself, from both sides of one
seed, scores exactly 0.

**Hall of fame** (:class:`HallOfFame`). After each generation (every ``hall_of_fame_every``-th)
the generation's best candidate (highest fitness, the first on a tie) joins it; it keeps the
``hall_of_fame_size`` most recent. It is plain JSON data (networks as
:meth:`~ggp_agents.network.Network.to_dict`) in every checkpoint, so a resumed run continues
exactly.

**Log.** :meth:`SelfPlayBackend.after_generation` adds to each generation's log row the
generation best's win rate (a drawn match, cut by ``max_cycles``, counts half) and mean point
difference over ``log_matches`` fixed matches (the same every generation, both sides) against
the computer (``win_rate_computer``, ``point_difference_computer``) and against the hall of
fame before the new champion joins it (``win_rate_hall_of_fame``,
``point_difference_hall_of_fame``; None while it is empty).

**Champion files.** A self-play champion.json carries the two-player id; outside training it
plays against the computer paddle (:func:`make_versus_computer`: the agent is ``paddle_0``),
which is also what the trainer's held-out evaluation measures. :func:`record_match` records a
champion against the computer or against a champion (itself by default) to MP4 or GIF.
"""

from __future__ import annotations

import difflib
import inspect
import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from gymnasium.utils import seeding

from ggp_agents.config import Config, option
from ggp_agents.evaluation import EnvTask, EvalResult
from ggp_agents.network import Network, NetworkBatch, stack
from ggp_agents.spaces import SpaceAdapter

__all__ = [
    "SELFPLAY_IDS",
    "SelfPlayConfig",
    "SelfPlayTask",
    "SelfPlayBackend",
    "HallOfFame",
    "Match",
    "MatchResult",
    "is_two_player",
    "check_selfplay_id",
    "agent_spaces",
    "computer_skill",
    "make_versus_computer",
    "match_schedule",
    "play_match",
    "play_matches",
    "record_match",
]

#: Two-player ids self-play trains on, and the single-player Gymnasium id of the same game
#: against the computer (same rules object, the agent as ``paddle_0``).
SELFPLAY_IDS = {"ggp/pong_v0": "ggp/Pong-v0"}

COMPUTER = "computer"  #: the opponent name of the built-in computer paddle in a :class:`Match`
_HOF_FORMAT = "ggp-hall-of-fame"
_HOF_VERSION = 1
#: where the fixed matches of the log come from (apart from every run's training seeds)
_LOG_SEEDS = np.random.SeedSequence(0x5E1F_9A7, spawn_key=(2,))
_PETTINGZOO_STYLE = re.compile(r"_v\d+$")


# ------------------------------------------------------------------------------- env ids
def _import_games() -> None:
    import ggp_envs  # noqa: F401  (registers ggp/ ids with Gymnasium and PettingZoo)


def _pettingzoo_spec(env_id: str):
    """PettingZoo's parallel-registry spec of ``env_id``, or None when it has none."""
    import pettingzoo
    from pettingzoo.env_registry.exceptions import PettingZooRegistryError

    try:
        return pettingzoo.spec("parallel", env_id)
    except PettingZooRegistryError:
        return None


def _selfplay_keys() -> dict:
    """PettingZoo's spelling of each self-play id ("ggp/pong-v0") -> ours ("ggp/pong_v0")."""
    from pettingzoo import EnvSpec

    return {EnvSpec(id=i).id: i for i in SELFPLAY_IDS}


def is_two_player(env_id) -> bool:
    """Whether ``env_id`` is a two-player id to train by self-play (in PettingZoo's registry).

    A Gymnasium id (``"ggp/Pong-v0"``, ``"module:Id"``) is False. An id in neither registry
    that is written PettingZoo's way (``name_vN``) or names an unknown version of a PettingZoo
    env is a ValueError listing the self-play ids, since a Gymnasium suggestion would mislead.
    """
    if not isinstance(env_id, str) or not env_id or ":" in env_id:
        return False
    import gymnasium as gym

    _import_games()
    if env_id in gym.registry:
        return False
    if _pettingzoo_spec(env_id) is not None:
        return True
    import pettingzoo

    key = pettingzoo.EnvSpec(id=env_id).id if re.fullmatch(r"[\w.-]+(/[\w:.-]+)?", env_id) else env_id
    same_name = key.rsplit("-v", 1)[0] in {k.rsplit("-v", 1)[0] for k in pettingzoo.parallel_registry}
    if _PETTINGZOO_STYLE.search(env_id) or same_name:
        raise ValueError(_unknown_two_player(env_id))
    return False


def _unknown_two_player(env_id: str) -> str:
    import pettingzoo

    keys = _selfplay_keys()
    names = {k: keys.get(k, k) for k in pettingzoo.parallel_registry}
    key = env_id.replace("_v", "-v")
    close = difflib.get_close_matches(key, list(names), n=3, cutoff=0.6)
    hint = f"; did you mean {', '.join(repr(names[c]) for c in close)}?" if close else ""
    return (
        f"unknown two-player env id {env_id!r}{hint} Self-play trains on: {', '.join(SELFPLAY_IDS)} "
        "(`ggp envs` lists the single-player ids)"
    )


def check_selfplay_id(env_id: str) -> str:
    """Our spelling of a self-play id (``"ggp/pong-v0"`` -> ``"ggp/pong_v0"``); else a ValueError.

    A PettingZoo id that self-play does not know (``"butterfly/pistonball_v6"``) is refused with
    the list of the ones it does: self-play needs the game's rules for its computer opponent.
    """
    if not isinstance(env_id, str) or not env_id:
        raise ValueError(f"invalid env id {env_id!r}: self-play trains on {', '.join(SELFPLAY_IDS)}")
    _import_games()
    spec = _pettingzoo_spec(env_id)
    if spec is None:
        raise ValueError(_unknown_two_player(env_id))
    ours = _selfplay_keys().get(spec.id)
    if ours is None:
        raise ValueError(
            f"{env_id!r} is a PettingZoo env, but self-play trains only on {', '.join(SELFPLAY_IDS)} "
            "(it plays their rules directly, against their built-in computer opponent)"
        )
    return ours


def _check_env_kwargs(env_id: str, env_kwargs: dict | None) -> dict:
    """``env_kwargs`` if ``pong_v0.parallel_env`` accepts them (render_mode is not a training argument)."""
    from ggp_envs import pong_v0

    kwargs = dict(env_kwargs or {})
    if "render_mode" in kwargs:
        raise ValueError(f"cannot make {env_id} with arguments {env_kwargs!r}: render_mode is not a training argument")
    try:
        env = pong_v0.parallel_env(**kwargs)
    except (TypeError, ValueError) as e:
        raise ValueError(f"cannot make {env_id} with arguments {env_kwargs!r}: {e}") from None
    env.close()
    return kwargs


def agent_spaces(env_id: str, env_kwargs: dict | None = None) -> tuple:
    """``(observation_space, action_space)`` of one agent of the two-player env (the same for both).

    The env is made through PettingZoo's registry (``pettingzoo.make("parallel", env_id)``).
    """
    import pettingzoo

    check_selfplay_id(env_id)
    kwargs = _check_env_kwargs(env_id, env_kwargs)
    env = pettingzoo.make("parallel", env_id, **kwargs)
    try:
        first, *others = env.possible_agents
        obs, act = env.observation_space(first), env.action_space(first)
        for agent in others:
            if env.observation_space(agent) != obs or env.action_space(agent) != act:
                raise ValueError(f"{env_id}: agents {first} and {agent} have different spaces; self-play needs one policy for both")
        return obs, act
    finally:
        env.close()


def computer_skill() -> dict:
    """The default computer paddle of ``ggp/Pong-v0`` (read from its constructor, not restated)."""
    from ggp_envs.pong.single import PongEnv

    params = inspect.signature(PongEnv.__init__).parameters
    return {k: params[f"computer_{k}"].default for k in ("speed", "reaction", "error")}


def make_versus_computer(env_id: str, env_kwargs: dict | None = None, render_mode: str | None = None):
    """A Gymnasium env of the two-player game in which the agent (``paddle_0``) plays the computer.

    For ``ggp/pong_v0`` that is ``ggp/Pong-v0`` (the same rules object, observation and actions
    as ``paddle_0``'s) with the two-player arguments passed on: ``target_score`` as it is,
    ``max_cycles`` as ``max_episode_steps``. Used for a self-play champion outside training
    (held-out evaluation, ``ggp eval``, ``ggp play``, recording).
    """
    import gymnasium as gym

    single = SELFPLAY_IDS[check_selfplay_id(env_id)]
    kwargs = _check_env_kwargs(env_id, env_kwargs)
    made = {}
    if "target_score" in kwargs:
        made["target_score"] = kwargs["target_score"]
    if "max_cycles" in kwargs:
        made["max_episode_steps"] = kwargs["max_cycles"]
    if render_mode is not None:
        made["render_mode"] = render_mode
    return gym.make(single, disable_env_checker=True, **made)


# ------------------------------------------------------------------------------ config
@dataclass(frozen=True)
class SelfPlayConfig(Config):
    """How :class:`SelfPlayBackend` scores candidates and keeps its hall of fame."""

    target_score: int = option(3, "points that end a training match (the env argument target_score, if given, wins)", low=1, high=100)
    max_cycles: int = option(20_000, "frames after which a match is cut (a draw unless the score differs)", low=1)
    opponents: int = option(2, "hall-of-fame members each candidate meets per seed (each from both sides)", low=0)
    computer_weight: float = option(0.5, "weight of the computer matches in the fitness (the rest: hall of fame)", low=0.0, high=1.0)
    save_weight: float = option(0.5, "weight of the save rate (balls returned / balls that came) added to each match's point difference", low=0.0)
    hall_of_fame_size: int = option(10, "most recent champions kept in the hall of fame", low=1)
    hall_of_fame_every: int = option(1, "a generation's best joins the hall of fame every this many generations", low=1)
    log_matches: int = option(20, "fixed matches (half per side) behind each logged win rate", low=2)


# ------------------------------------------------------------------------------- matches
@dataclass(frozen=True)
class Match:
    """One scheduled match: reset seed, opponent (:data:`COMPUTER` or a hall-of-fame index), the candidate's side."""

    seed: int
    opponent: str | int
    side: int  # 0: the candidate is paddle_0 (left); 1: paddle_1 (right)


@dataclass(frozen=True)
class MatchResult:
    """Points from the candidate's view and the frames played."""

    points: int
    opponent_points: int
    frames: int
    returns: int = 0  #: balls the candidate returned
    opponent_returns: int = 0

    @property
    def save_rate(self) -> float:
        """Balls returned out of the balls that came to the candidate's end (returned or lost), 0 if none came."""
        came = self.returns + self.opponent_points
        return self.returns / came if came else 0.0

    @property
    def difference(self) -> int:
        return self.points - self.opponent_points

    @property
    def win(self) -> float:
        """1 for a win, 0 for a loss, 0.5 for a match cut level by ``max_cycles``."""
        return 1.0 if self.points > self.opponent_points else 0.0 if self.points < self.opponent_points else 0.5


def match_schedule(seeds, hall_of_fame_size: int, opponents: int) -> list[Match]:
    """Every candidate's matches for a generation with these reset ``seeds`` (see the module docstring).

    Per seed: the computer from side 0 and side 1, then ``min(opponents, hall_of_fame_size)``
    hall-of-fame members drawn without replacement from ``default_rng(SeedSequence(seeds))``,
    each from side 0 and side 1.
    """
    seeds = [int(s) for s in seeds]
    rng = np.random.default_rng(np.random.SeedSequence(seeds))
    k = min(int(opponents), int(hall_of_fame_size))
    matches = []
    for s in seeds:
        matches += [Match(s, COMPUTER, 0), Match(s, COMPUTER, 1)]
        if k:
            for i in sorted(int(j) for j in rng.choice(hall_of_fame_size, size=k, replace=False)):
                matches += [Match(s, i, 0), Match(s, i, 1)]
    return matches


def play_match(candidate: Network, opponent: Network | str, seed: int, side: int, adapter: SpaceAdapter,
               target_score: int = 3, max_cycles: int = 20_000, computer: dict | None = None) -> MatchResult:
    """One match of Pong from ``reset(seed=seed)``: ``candidate`` on ``side`` against ``opponent``.

    ``opponent`` is a network (on the other side, seeing its own mirrored view) or
    :data:`COMPUTER` (the computer paddle of ``computer`` skill, default :func:`computer_skill`,
    moving at its speed). The match is exactly ``pong_v0.parallel_env(target_score=...)``
    stepped with these players' actions after ``reset(seed=seed)``.
    """
    return play_matches([candidate], opponent, seed, side, adapter, target_score, max_cycles, computer)[0]


def play_matches(candidates, opponent: Network | str, seed: int, side: int, adapter: SpaceAdapter,
                 target_score: int = 3, max_cycles: int = 20_000, computer: dict | None = None) -> list[MatchResult]:
    """:func:`play_match` for every one of ``candidates`` (networks, or their :func:`stack`) at once.

    Each candidate gets its own rules object, seeded alike, so all face the same serves; the games
    run in lockstep, one batched forward pass of the candidates (and one of a network opponent)
    per frame, until every match has ended.
    """
    from ggp_envs.pong import rules as R

    batch = candidates if isinstance(candidates, NetworkBatch) else stack(list(candidates))
    P = batch.P
    speeds = [R.PADDLE_SPEED, R.PADDLE_SPEED]
    skill = computer_skill() if computer is None else computer
    vs_computer = isinstance(opponent, str)
    if vs_computer:
        if opponent != COMPUTER:
            raise ValueError(f"invalid opponent {opponent!r}: expected a Network or {COMPUTER!r}")
        speeds[1 - side] = float(skill["speed"])
    elif not isinstance(opponent, Network):
        raise ValueError(f"invalid opponent {opponent!r}: expected a Network or {COMPUTER!r}")
    # as the envs' reset(seed=...) seeds their np_random, one generator per game
    games = [R.PongRules(seeding.np_random(int(seed))[0], target_score, *speeds) for _ in range(P)]
    paddles = []
    if vs_computer:
        paddles = [R.ComputerPaddle(g, 1 - side, skill["reaction"], skill["error"]) for g in games]
        for paddle in paddles:
            paddle.reset()
    decode, encode = adapter.decode, adapter.encode
    X = np.zeros((P, 1, batch.n_inputs))  # rows of finished games keep their last input
    Y = np.zeros((P, batch.n_inputs))
    returns = [[0, 0] for _ in range(P)]
    frames = [0] * P
    active = list(range(P))
    t = 0
    while active and t < max_cycles:
        for i in active:
            X[i, 0] = encode(games[i].observe(side))
        out = batch.activate(X)[:, 0]
        if not vs_computer:
            for j, i in enumerate(active):
                Y[j] = encode(games[i].observe(1 - side))
            other = opponent.activate_batch(Y[: len(active)])
        t += 1
        still = []
        for j, i in enumerate(active):
            g = games[i]
            a = decode(out[i])
            b = paddles[i].act() if vs_computer else decode(other[j])
            vx = g.vx
            scorer = g.step(a, b) if side == 0 else g.step(b, a)
            if scorer >= 0:
                if g.score_left >= target_score or g.score_right >= target_score:
                    frames[i] = t
                    continue
            elif (vx < 0.0) != (g.vx < 0.0):  # the ball turned at a paddle: the one it was going to
                returns[i][0 if vx < 0.0 else 1] += 1
            still.append(i)
        active = still
    for i in active:
        frames[i] = t
    results = []
    for g, n, r in zip(games, frames, returns):
        scores = (g.score_left, g.score_right)
        results.append(MatchResult(scores[side], scores[1 - side], n, r[side], r[1 - side]))
    return results


# --------------------------------------------------------------------------- hall of fame
class HallOfFame:
    """Earlier champions as networks, the most recent ``size`` kept, as plain JSON data."""

    def __init__(self, size: int = 10, every: int = 1):
        self.size, self.every = int(size), int(every)
        self.members: list[tuple[int, Network]] = []  # (generation it was best in, network)
        self.offered = 0  # generations offered so far (every ``every``-th is taken)

    def __len__(self) -> int:
        return len(self.members)

    def networks(self) -> list[Network]:
        return [n for _, n in self.members]

    def offer(self, generation: int, network: Network) -> bool:
        """Consider a generation's best; True if it joined (dropping the oldest beyond ``size``)."""
        taken = self.offered % self.every == 0
        self.offered += 1
        if taken:
            self.members.append((int(generation), network))
            del self.members[: -self.size]
        return taken

    def state_dict(self) -> dict:
        return {
            "format": _HOF_FORMAT,
            "format_version": _HOF_VERSION,
            "offered": self.offered,
            "members": [{"generation": g, "network": n.to_dict()} for g, n in self.members],
        }

    def load_state_dict(self, state: dict) -> None:
        if not isinstance(state, dict) or state.get("format") != _HOF_FORMAT:
            raise ValueError(f"not a hall-of-fame state: expected format {_HOF_FORMAT!r}")
        if state.get("format_version") != _HOF_VERSION:
            raise ValueError(f"hall-of-fame state has format_version {state.get('format_version')!r}; this ggp reads {_HOF_VERSION}")
        self.offered = int(state["offered"])
        self.members = [(int(m["generation"]), Network.from_dict(m["network"])) for m in state["members"]][-self.size :]


# ------------------------------------------------------------------------------ backend
@dataclass(frozen=True)
class SelfPlayTask(EnvTask):
    """An :class:`EnvTask` for a two-player id: ``make()`` gives the game against the computer.

    What the trainer's held-out evaluation plays (training matches are :class:`SelfPlayBackend`'s).
    Its ``target_score`` is the training matches' unless the env arguments set one. ``selfplay``
    holds the run's :class:`SelfPlayConfig` fields (plain data, so the task stays picklable).
    """

    selfplay: dict = field(default_factory=dict)

    @property
    def config(self) -> "SelfPlayConfig":
        return SelfPlayConfig.from_dict(self.selfplay)

    def make(self):
        kwargs = {"target_score": self.config.target_score, **self.env_kwargs}
        env = make_versus_computer(self.env_id, kwargs)
        return env, SpaceAdapter(env.observation_space, env.action_space, self.output_activation)


class SelfPlayBackend:
    """The evaluator of a self-play run: matches against the computer and a hall of fame.

    Keeps the backend contract (``name``, ``evaluate(networks, seeds) -> EvalResult``,
    ``close()``) and the trainer's stateful-evaluator hooks (``after_generation``,
    ``state_dict``, ``load_state_dict``). Evaluation is serial; ``workers`` is accepted for the
    contract and must be None or 1.
    """

    name = "selfplay"

    def __init__(self, task: EnvTask, workers: int | None = None, config: SelfPlayConfig | None = None):
        if workers not in (None, 1):
            raise ValueError(f"invalid workers={workers!r} for self-play: it evaluates serially (None or 1)")
        if task.fitness_key is not None:
            raise ValueError(
                f"fitness_key={task.fitness_key!r} does not apply to self-play: its fitness is the point difference of its matches"
            )
        self.env_id = check_selfplay_id(task.env_id)
        if config is None:
            config = task.config if isinstance(task, SelfPlayTask) else SelfPlayConfig()
        self.config = config
        env_kwargs = _check_env_kwargs(task.env_id, task.env_kwargs)
        self.target_score = int(env_kwargs.get("target_score", self.config.target_score))
        self.max_cycles = int(env_kwargs.get("max_cycles", self.config.max_cycles))
        self.task = task
        self.adapter = SpaceAdapter(*agent_spaces(task.env_id, env_kwargs), task.output_activation)
        self.computer = computer_skill()
        self.hall_of_fame = HallOfFame(self.config.hall_of_fame_size, self.config.hall_of_fame_every)
        n = self.config.log_matches
        self.log_seeds = [int(s) for s in _LOG_SEEDS.generate_state(math.ceil(n / 2))]
        self._last_networks: list[Network] | None = None
        self._closed = False

    # ------------------------------------------------------------------ matches
    def play(self, candidate: Network, opponent: Network | str, seed: int, side: int) -> MatchResult:
        """One match of this run's length (see :func:`play_match`)."""
        return play_match(candidate, opponent, seed, side, self.adapter, self.target_score, self.max_cycles, self.computer)

    def schedule(self, seeds) -> list[Match]:
        return match_schedule(seeds, len(self.hall_of_fame), self.config.opponents)

    def fitnesses(self, networks, matches: list[Match]) -> tuple[np.ndarray, int]:
        """``(fitness per network, frames played)`` over ``matches`` (see the module docstring).

        Each match is played by all the networks at once (:func:`play_matches`).
        """
        batch = stack(list(networks))
        hof = self.hall_of_fame.networks()
        w, save = self.config.computer_weight, self.config.save_weight
        computer, others = np.zeros(batch.P), np.zeros(batch.P)
        n_computer = n_others = frames = 0
        for m in matches:
            opponent = COMPUTER if m.opponent == COMPUTER else hof[m.opponent]
            results = play_matches(batch, opponent, m.seed, m.side, self.adapter, self.target_score, self.max_cycles, self.computer)
            score = np.array([r.difference + save * r.save_rate for r in results])
            if m.opponent == COMPUTER:
                computer += score
                n_computer += 1
            else:
                others += score
                n_others += 1
            frames += sum(r.frames for r in results)
        f = computer / n_computer
        if n_others:
            f = w * f + (1.0 - w) * (others / n_others)
        return f, frames

    # ----------------------------------------------------------------- contract
    def evaluate(self, networks: list[Network], seeds: list[int]) -> EvalResult:
        if self._closed:
            raise RuntimeError("this SelfPlayBackend is closed")
        networks = list(networks)
        fitnesses, steps = self.fitnesses(networks, self.schedule(seeds))
        self._last_networks = networks
        return EvalResult(fitnesses, steps)

    def log_matches(self, network: Network, opponents: list[Network | str]) -> dict:
        """Win rate and mean point difference of ``network`` over the fixed log matches.

        Match ``i`` uses log seed ``i // 2``, side ``i % 2`` and opponent ``opponents[(i // 2) % len]``.
        """
        results = [
            self.play(network, opponents[(i // 2) % len(opponents)], self.log_seeds[i // 2], i % 2)
            for i in range(self.config.log_matches)
        ]
        n = len(results)
        return {"win_rate": math.fsum(r.win for r in results) / n, "point_difference": math.fsum(r.difference for r in results) / n}

    def after_generation(self, strategy, result: EvalResult) -> dict:
        """Log the generation best's win rates, then offer it to the hall of fame."""
        if self._last_networks is None:
            raise RuntimeError("after_generation() before evaluate(): there is no generation to take a champion from")
        f = np.asarray(result.fitnesses, dtype=np.float64)
        best = self._last_networks[int(np.argmax(np.where(np.isnan(f), -np.inf, f)))]
        vs_computer = self.log_matches(best, [COMPUTER])
        row = {"win_rate_computer": vs_computer["win_rate"], "point_difference_computer": vs_computer["point_difference"]}
        if len(self.hall_of_fame):
            vs_hof = self.log_matches(best, self.hall_of_fame.networks())
            row.update(win_rate_hall_of_fame=vs_hof["win_rate"], point_difference_hall_of_fame=vs_hof["point_difference"])
        else:
            row.update(win_rate_hall_of_fame=None, point_difference_hall_of_fame=None)
        row["hall_of_fame"] = len(self.hall_of_fame)  # its size while this generation was scored
        self.hall_of_fame.offer(strategy.generation - 1, best)
        self._last_networks = None
        return row

    def state_dict(self) -> dict:
        return {"hall_of_fame": self.hall_of_fame.state_dict()}

    def load_state_dict(self, state: dict) -> None:
        self.hall_of_fame.load_state_dict(state["hall_of_fame"])

    def close(self) -> None:
        self._closed = True


# -------------------------------------------------------------------------------- record
def record_match(
    champion,
    out: str | os.PathLike,
    opponent: str = COMPUTER,
    seed: int = 0,
    target_score: int | None = None,
    fps: float | None = None,
    max_cycles: int | None = 3000,
) -> Path:
    """Record a self-play champion (a champion.json, its run directory or a loaded Champion) in a match.

    ``opponent`` is ``"computer"`` (the champion as ``paddle_0`` in ``ggp/Pong-v0``, the
    default computer paddle on the right), ``"champion"`` (itself on the other side) or the
    path of another champion (as ``paddle_1``); both of the latter in
    ``pong_v0.parallel_env(render_mode="rgb_array")``. One match from ``reset(seed=seed)`` to
    ``target_score`` (default: the champion's env arguments', else the env's) or ``max_cycles``
    frames (None: no cut). ``out`` is ``.mp4`` or ``.gif``, written as
    :func:`ggp_agents.reports.record.record` writes them. Returns ``out``.
    """
    import pettingzoo

    from ggp_agents.champion import Champion, load_champion
    from ggp_agents.reports.record import Overlay, as_rgb_frame, check_format, env_render_fps, video_writer

    out = Path(out)
    check_format(out)  # before any work: an unknown suffix is an error at once
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
        raise ValueError(f"invalid seed={seed!r}: expected an integer >= 0")
    if max_cycles is not None and (isinstance(max_cycles, bool) or not isinstance(max_cycles, (int, np.integer)) or max_cycles < 1):
        raise ValueError(f"invalid max_cycles={max_cycles!r}: expected an integer >= 1 or None")
    if not isinstance(champion, Champion):
        champion = load_champion(champion)
    env_id = check_selfplay_id(champion.env_id)
    kwargs = dict(champion.env_kwargs)
    if target_score is not None:
        kwargs["target_score"] = target_score
    adapter = SpaceAdapter(*agent_spaces(env_id, kwargs), champion.network.output_activation)
    if adapter.signature() != champion.data["spaces"]:
        raise ValueError(f"{champion.path}: {env_id} now has spaces {adapter.signature()}, but the champion was trained on {champion.data['spaces']}")
    if opponent == COMPUTER:
        env = make_versus_computer(env_id, kwargs, render_mode="rgb_array")
        title = "champion vs computer"
    else:
        if opponent == "champion":
            other = champion
        else:
            other = load_champion(opponent)
            check_selfplay_id(other.env_id)
            if other.data["spaces"] != champion.data["spaces"]:
                raise ValueError(f"{other.path} was trained on other spaces than {champion.path}; they cannot play each other")
        env = pettingzoo.make("parallel", env_id, render_mode="rgb_array", **kwargs)
        title = "champion vs champion"
    fps = float(fps) if fps is not None else env_render_fps(env)
    try:
        with video_writer(out, fps) as writer:
            overlay = None
            if opponent == COMPUTER:
                obs, info = env.reset(seed=int(seed))
                score = lambda: f"{info['score']} : {info['opponent_score']}"  # noqa: E731
            else:
                observations, infos = env.reset(seed=int(seed))
                score = lambda: f"{infos['paddle_0']['score']} : {infos['paddle_1']['score']}"  # noqa: E731
            steps, done = 0, False
            while True:
                frame = as_rgb_frame(env.render())
                overlay = overlay or Overlay(frame.shape[0])
                writer.append(overlay.draw(frame, f"{title}   {score()}"))
                if done or steps == max_cycles:
                    break
                if opponent == COMPUTER:
                    obs, _, terminated, truncated, info = env.step(champion.act(adapter, obs))
                    done = terminated or truncated
                else:
                    actions = {"paddle_0": champion.act(adapter, observations["paddle_0"]),
                               "paddle_1": other.act(adapter, observations["paddle_1"])}
                    observations, _, terminations, truncations, infos = env.step(actions)
                    done = any(terminations.values()) or any(truncations.values())
                steps += 1
    finally:
        env.close()
    return out
