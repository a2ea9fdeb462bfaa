"""Play a ggp game from the keyboard in a pygame window: ``python -m ggp_envs.keyboard ggp/Snake-v0``.

:func:`play` runs one window over a game made in ``rgb_array`` mode: the game's frame, and above
it the score, the game's keys (its ``keyboard_help``) and the window's own keys: **R** restarts,
**P** pauses, **Esc** or **Q** quits (so do the window's close button and Ctrl-C). It steps at the
game's native speed (``metadata["render_fps"]``) and, once an episode is over, holds the last
frame until R or a quit.

- A Gymnasium game (``ggp/FlappyBird-v0``...) is played with its ``get_keys_to_action()``: a held
  combination acts every step (a press that was let go before the step still acts once), any
  other combination is its ``keyboard_noop``; a game with ``keyboard_hold = False`` (Snake) acts
  once per press instead.
- A two-player game (``ggp/pong_v0``, a PettingZoo ``ParallelEnv`` whose ``get_keys_to_action``
  takes the agent) gives each agent its own keys (W/S and the arrows), or a ``policies`` entry
  plays an agent: ``policies={"paddle_1": new_player}``, where ``new_player()`` returns a fresh
  ``act(observation) -> action`` for each episode. A person alone at the keyboard then has every
  keyboard agent's keys.

:func:`ggp_envs.keys.key_bindings` is how the games write their ``get_keys_to_action()`` mappings.

``max_frames`` and ``events`` (a function returning the pygame events of a frame, by default
``pygame.event.get``) let a test drive the loop headless (``SDL_VIDEODRIVER=dummy``); ``fps=0``
runs it as fast as it goes. pygame is imported on the first call.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np

from ggp_envs.canvas import load_pygame

__all__ = ["CONTROLS", "PlayResult", "make_for_keyboard", "play", "playable_ids"]

#: The window's own keys, in words.
CONTROLS = "R: restart, P: pause, Esc or Q: quit"
_HUD_FONT = 18  # px
_LINE = 20  # px between HUD lines
_PAD = 6  # px around the HUD text
_MIN_HEIGHT = 480  # frames smaller than this are shown at the largest whole zoom that stays under it


@dataclass
class PlayResult:
    """What a :func:`play` session did."""

    frames: int = 0  #: frames shown
    steps: int = 0  #: env steps over all episodes
    episodes: int = 0  #: episodes started (1 + restarts)
    ended_by: str = ""  #: "quit key", "window" (closed) or "max_frames"
    scores: list[str] = field(default_factory=list)  #: each episode's last score line, in order


# ----------------------------------------------------------------------------- keys
class _Keys:
    """The keys held now, and the ones pressed since the last step (a tap between two steps counts)."""

    def __init__(self):
        self.held: set[int] = set()
        self.fresh: set[int] = set()

    def press(self, key: int) -> None:
        self.held.add(key)
        self.fresh.add(key)

    def release(self, key: int) -> None:
        self.held.discard(key)

    def action(self, mapping: Mapping, relevant: set[int], noop, hold: bool):
        """The mapping's action for the keys down (``hold``) or pressed since the last step."""
        down = (self.held | self.fresh) if hold else self.fresh
        return mapping.get(tuple(sorted(k for k in down if k in relevant)), noop)

    def stepped(self) -> None:
        self.fresh.clear()


@dataclass
class _Seat:
    """One side of a game: a keyboard mapping, or a player made fresh for each episode."""

    label: str
    mapping: dict | None = None
    noop: Any = None
    hold: bool = True
    keys_help: str = ""
    new_player: Callable[[], Callable] | None = None
    act: Callable | None = None

    @property
    def relevant(self) -> set[int]:
        return {k for combo in self.mapping for k in combo}

    def action(self, keys: _Keys, obs):
        if self.mapping is None:
            return self.act(obs)
        return keys.action(self.mapping, self.relevant, self.noop, self.hold)


# ---------------------------------------------------------------------------- games
class _OnePlayer:
    """A Gymnasium env played from the keyboard."""

    def __init__(self, env: gym.Env):
        self.env = env
        get = env.get_wrapper_attr if isinstance(env, gym.Wrapper) else lambda name: getattr(env, name)
        try:
            mapping = get("get_keys_to_action")()
        except AttributeError:
            raise ValueError(f"{_name(env)} has no keyboard controls (get_keys_to_action); ggp's games all have them") from None
        noop = _attr(get, "keyboard_noop", 0)
        self.seat = _Seat("you", mapping, noop, bool(_attr(get, "keyboard_hold", True)))
        self.help = _attr(get, "keyboard_help", "") or _describe(mapping)
        self.obs, self.info, self.over = None, {}, False

    def reset(self, seed: int | None) -> None:
        self.obs, self.info = self.env.reset(seed=seed)
        self.over = False

    def step(self, keys: _Keys):
        action = self.seat.action(keys, self.obs)
        self.obs, _, terminated, truncated, self.info = self.env.step(action)
        self.over = bool(terminated or truncated)
        return action, self.info

    def score(self) -> str:
        info = self.info
        if "score" in info and "opponent_score" in info:
            return f"you {_shown(info['score'])} : {_shown(info['opponent_score'])} computer"
        if "score" in info:
            return f"score {_shown(info['score'])}"
        return ""

    def render(self):
        return self.env.render()


class _TwoPlayer:
    """A PettingZoo ParallelEnv whose ``get_keys_to_action(agent)`` gives each agent its keys."""

    def __init__(self, env, policies: Mapping[str, Callable[[], Callable]], labels: Mapping[str, str]):
        self.env = env
        agents = list(env.possible_agents)
        unknown = sorted(set(policies) - set(agents))
        if unknown:
            raise ValueError(f"unknown agent(s) {', '.join(unknown)} in policies: {_name(env)}'s agents are {', '.join(agents)}")
        keyboard = [a for a in agents if a not in policies]
        helps = getattr(env, "keyboard_help", {})
        self.seats: dict[str, _Seat] = {}
        for agent in agents:
            if agent in policies:
                self.seats[agent] = _Seat(labels.get(agent, agent), new_player=policies[agent])
            else:
                # a person alone at the keyboard gets every keyboard agent's keys
                mapping = {}
                for other in agents if len(keyboard) == 1 else [agent]:
                    mapping.update(env.get_keys_to_action(other))
                words = helps.get(agent, "") if len(keyboard) > 1 else " or ".join(helps[a] for a in agents if a in helps)
                self.seats[agent] = _Seat(labels.get(agent, agent), mapping, getattr(env, "keyboard_noop", 0), keys_help=words or _describe(mapping))
        self.help = "; ".join(f"{s.label}: {s.keys_help}" for s in self.seats.values() if s.mapping is not None)
        self.observations, self.infos, self.over = {}, {}, False

    def reset(self, seed: int | None) -> None:
        self.observations, self.infos = self.env.reset(seed=seed)
        for seat in self.seats.values():
            if seat.new_player is not None:
                seat.act = seat.new_player()
        self.over = False

    def step(self, keys: _Keys):
        actions = {a: seat.action(keys, self.observations[a]) for a, seat in self.seats.items()}
        self.observations, _, terminations, truncations, self.infos = self.env.step(actions)
        self.over = any(terminations.values()) or any(truncations.values()) or not self.env.agents
        return actions, self.infos

    def score(self) -> str:
        if not all("score" in self.infos.get(a, {}) for a in self.seats):
            return ""
        (a, sa), (b, sb) = list(self.seats.items())[:2]
        return f"{sa.label} {_shown(self.infos[a]['score'])} : {_shown(self.infos[b]['score'])} {sb.label}"

    def render(self):
        return self.env.render()


def _attr(get, name: str, default):
    try:
        return get(name)
    except AttributeError:
        return default


def _name(env) -> str:
    spec = getattr(env, "spec", None)
    return spec.id if spec is not None else type(getattr(env, "unwrapped", env)).__name__


def _shown(x) -> str:
    if isinstance(x, (float, np.floating)):
        return str(int(x)) if float(x).is_integer() else f"{float(x):.2f}"
    return str(x)


def _describe(mapping: Mapping) -> str:
    """Keys in words from the mapping itself, for a game without ``keyboard_help``."""
    pygame = load_pygame()
    return ", ".join(f"{'+'.join(pygame.key.name(k) for k in combo)}: {action}" for combo, action in mapping.items())


# ----------------------------------------------------------------------------- make
def make_for_keyboard(env_id: str, env_kwargs: dict | None = None):
    """The game ``env_id`` in ``rgb_array`` mode: ``gym.make``, or PettingZoo's parallel env for a
    PettingZoo id (``ggp/pong_v0``). An unknown id is a ValueError naming the playable ids."""
    kwargs = {**(env_kwargs or {}), "render_mode": "rgb_array"}
    if env_id in gym.registry:
        return gym.make(env_id, **kwargs)
    import pettingzoo
    from pettingzoo.env_registry.exceptions import PettingZooRegistryError

    try:
        return pettingzoo.make("parallel", env_id, **kwargs)
    except PettingZooRegistryError:  # not an id PettingZoo knows either
        pass
    raise ValueError(f"unknown env id {env_id!r}: expected one of {', '.join(playable_ids())}")


def playable_ids() -> list[str]:
    """ggp's ids that have keyboard controls."""
    from ggp_envs import ENVS
    from ggp_envs.pong_v0 import ID

    return [*ENVS, ID]


# ----------------------------------------------------------------------------- play
def play(
    env,
    *,
    policies: Mapping[str, Callable[[], Callable]] | None = None,
    labels: Mapping[str, str] | None = None,
    title: str | None = None,
    seed: int | None = None,
    fps: float | None = None,
    zoom: int | None = None,
    max_frames: int | None = None,
    events: Callable[[], Iterable] | None = None,
    callback: Callable[[int, Any, Any], None] | None = None,
) -> PlayResult:
    """Play ``env`` (made with ``render_mode="rgb_array"``, see :func:`make_for_keyboard`) in a window.

    ``policies`` and ``labels`` (two-player games): the agents a program plays and the names the
    score line gives the sides. ``seed``: the first episode's reset seed (restart ``n`` uses
    ``seed + n``; None: unseeded). ``fps``: steps per second (None: the game's ``render_fps``;
    0: no limit). ``zoom``: whole-number scale of the frame (None: the largest that keeps it
    under 480 px high, at least 1). ``max_frames``: stop after that many frames (None: play until
    a quit). ``events``: returns each frame's pygame events (None: ``pygame.event.get``).
    ``callback(episode, action, info)`` runs after every step (``action`` and ``info`` are per-agent
    dicts in a two-player game). The env is not closed. Returns a :class:`PlayResult`.
    """
    if getattr(env, "render_mode", None) != "rgb_array":
        raise ValueError(f"play needs an env made with render_mode='rgb_array', got render_mode={getattr(env, 'render_mode', None)!r}")
    _check_optional_count("max_frames", max_frames, 1)
    _check_optional_count("zoom", zoom, 1)
    _check_optional_count("seed", seed, 0)
    if fps is None:
        fps = (getattr(env, "metadata", None) or {}).get("render_fps") or 30
    if isinstance(fps, bool) or not isinstance(fps, (int, float)) or not math.isfinite(fps) or fps < 0:
        raise ValueError(f"invalid fps={fps!r}: expected a number >= 0 (0: as fast as it goes) or None (the game's render_fps)")
    if hasattr(env, "possible_agents"):
        game = _TwoPlayer(env, dict(policies or {}), dict(labels or {}))
    elif policies:
        raise ValueError(f"policies are for two-player games; {_name(env)} is played by one person")
    else:
        game = _OnePlayer(env)

    pygame = load_pygame()
    pygame.display.init()
    if not pygame.font.get_init():
        pygame.font.init()
    font = pygame.font.Font(None, _HUD_FONT)
    result = PlayResult()
    keys, clock = _Keys(), pygame.time.Clock()
    quit_keys, restart_key, pause_key = {pygame.K_ESCAPE, pygame.K_q}, pygame.K_r, pygame.K_p
    game.reset(seed)
    result.episodes = 1
    frame = game.render()
    fh, fw = frame.shape[:2]
    scale = zoom or max(1, _MIN_HEIGHT // fh)
    width = max(fw * scale, 320)
    help_lines = _wrap(font, game.help, width - 2 * _PAD) + _wrap(font, CONTROLS, width - 2 * _PAD)
    hud = _PAD * 2 + _LINE * (1 + len(help_lines))
    screen = pygame.display.set_mode((width, hud + fh * scale))
    pygame.display.set_caption(title or f"ggp: {_name(env)}")
    paused = False
    get_events = events or pygame.event.get
    try:
        while True:
            restart = False
            for event in get_events():
                if event.type == pygame.QUIT:
                    result.ended_by = "window"
                elif event.type == pygame.KEYDOWN:
                    if event.key in quit_keys:
                        result.ended_by = "quit key"
                    elif event.key == restart_key:
                        restart = True
                    elif event.key == pause_key:
                        paused = not paused
                    else:
                        keys.press(event.key)
                elif event.type == pygame.KEYUP:
                    keys.release(event.key)
            if result.ended_by:
                break
            if restart:
                result.scores.append(game.score())
                game.reset(None if seed is None else seed + result.episodes)
                result.episodes += 1
                paused = False
            elif not paused and not game.over:
                action, info = game.step(keys)
                keys.stepped()
                result.steps += 1
                if callback is not None:
                    callback(result.episodes, action, info)
            status = game.score()
            if game.over:
                status += "   game over: R restarts"
            elif paused:
                status += "   paused: P goes on"
            frame = game.render()
            _show(pygame, screen, font, frame, scale, hud, [status.strip(), *help_lines])
            result.frames += 1
            if max_frames is not None and result.frames >= max_frames:
                result.ended_by = "max_frames"
                break
            if fps:
                clock.tick(fps)
    finally:
        result.scores.append(game.score())
        pygame.display.quit()
    return result


def _show(pygame, screen, font, frame, scale: int, hud: int, lines: list[str]) -> None:
    screen.fill((0, 0, 0))
    for i, text in enumerate(lines):
        screen.blit(font.render(text, True, (255, 255, 255) if i == 0 else (190, 190, 190)), (_PAD, _PAD + i * _LINE))
    surface = pygame.surfarray.make_surface(np.ascontiguousarray(np.asarray(frame)[:, :, :3].swapaxes(0, 1)))
    if scale != 1:
        surface = pygame.transform.scale(surface, (surface.get_width() * scale, surface.get_height() * scale))
    screen.blit(surface, ((screen.get_width() - surface.get_width()) // 2, hud))
    pygame.display.flip()


def _wrap(font, text: str, width: int) -> list[str]:
    """``text`` broken at spaces into lines no wider than ``width`` px (a long word stays whole)."""
    out, line = [], ""
    for word in text.split(" "):
        trial = f"{line} {word}" if line else word
        if line and font.size(trial)[0] > width:
            out.append(line)
            line = word
        else:
            line = trial
    return [*out, line]


def _check_optional_count(name: str, value, low: int) -> None:
    if value is not None and (isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low):
        raise ValueError(f"invalid {name}={value!r}: expected an integer >= {low} or None")


def main(argv: list[str] | None = None) -> int:
    import argparse

    parser = argparse.ArgumentParser(prog="python -m ggp_envs.keyboard", description="Play a ggp game from the keyboard.")
    parser.add_argument("env_id", help=f"one of {', '.join(playable_ids())}")
    parser.add_argument("--seed", type=int, default=None, help="the first episode's reset seed")
    args = parser.parse_args(argv)
    try:
        env = make_for_keyboard(args.env_id)
    except ValueError as e:
        parser.error(str(e))
    try:
        result = play(env, seed=args.seed)
    finally:
        env.close()
    print("; ".join(s for s in result.scores if s))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
