"""``ggp play ENV_ID``: a person at the keyboard, alone, against another person, the computer or a champion.

The window, the keys and the loop are the games' own (:mod:`ggp_envs.keyboard`); this module adds
what only the agents' side knows: which ids are two-player (:mod:`ggp_agents.envs`), the
versus-computer game of a two-player id, and champions (a path or a shipped name,
:func:`ggp_agents.champions.find_champion`) as the other player.

- ``play_env("ggp/Snake-v0")``: one person plays.
- ``play_env("ggp/pong_v0")``: two people on one keyboard, W/S (left) and the arrows (right).
- ``play_env("ggp/pong_v0", versus="computer")``: against the built-in computer paddle, which is
  the versus-computer game ``ggp/Pong-v0`` (a person on the left, W/S or the arrows).
- ``play_env("ggp/pong_v0", versus="pong")``: against a champion (a shipped name or a path) on
  the right; any champion whose spaces are one Pong paddle's plays, self-play or ``ggp/Pong-v0``.

:func:`what_to_play` reads ``ggp play``'s argument: an existing path or a shipped name is a
champion to watch, an id with keyboard controls is a game to play, anything else an error that
lists both.
"""

from __future__ import annotations

import os
from pathlib import Path

from ggp_agents.champion import Champion
from ggp_agents.champions import UnknownChampion, find_champion, shipped_names_hint
from ggp_agents.envs import agent_spaces, resolve
from ggp_agents.selfplay.matches import COMPUTER
from ggp_agents.spaces import SpaceAdapter
from ggp_envs import keyboard
from ggp_envs.keyboard import PlayResult, playable_ids

__all__ = ["COMPUTER", "play_env", "what_to_play"]


def what_to_play(text: str) -> Champion | str:
    """A :class:`Champion` (an existing path or a shipped name) or a playable env id; else
    :class:`~ggp_agents.champions.UnknownChampion` listing the shipped names and the playable ids."""
    path = Path(text)
    if path.is_file() or (path / "champion.json").is_file() or text not in playable_ids():
        try:
            return find_champion(text)
        except UnknownChampion:
            raise UnknownChampion(
                f"{text!r} is neither a champion (a champion.json, a run directory, a shipped name) nor an env id with keyboard "
                f"controls; {shipped_names_hint()}; env ids: {', '.join(playable_ids())}"
            ) from None
    return text


def play_env(env_id: str, *, versus: str | os.PathLike | None = None, env_kwargs: dict | None = None, seed: int | None = 0,
             **loop) -> PlayResult:
    """Play ``env_id`` from the keyboard (see the module docstring); ``versus`` is for two-player ids:
    None (two people), ``"computer"`` or a champion. ``loop`` goes to :func:`ggp_envs.keyboard.play`
    (``fps``, ``zoom``, ``max_frames``, ``events``, ``callback``). Returns its :class:`PlayResult`."""
    if env_id not in playable_ids():
        raise ValueError(f"{env_id!r} has no keyboard controls: expected one of {', '.join(playable_ids())}")
    ref = resolve(env_id, env_kwargs)
    policies, labels, title = {}, {}, None
    if not ref.two_player:
        if versus is not None:
            raise ValueError(f"versus (--versus) is for two-player ids ({', '.join(i for i in playable_ids() if resolve(i).two_player)}); "
                             f"{env_id} is played alone")
        env = keyboard.make_for_keyboard(env_id, ref.env_kwargs)
    elif versus == COMPUTER:
        env = keyboard.make_for_keyboard(ref.make_id, ref.make_kwargs)
        title = f"ggp: {env_id}, you against the computer ({ref.make_id})"
    else:
        env = keyboard.make_for_keyboard(env_id, ref.env_kwargs)
        labels = {"paddle_0": "left", "paddle_1": "right"}
        if versus is not None:
            try:
                champion = find_champion(versus)
                adapter = SpaceAdapter(*agent_spaces(ref), champion.network.output_activation)
                if adapter.signature() != champion.data["spaces"]:
                    raise ValueError(f"{champion.path} plays {champion.env_id}, whose spaces are not a {env_id} player's; it cannot take a side")
            except BaseException:
                env.close()
                raise
            policies = {"paddle_1": lambda: champion.policy(adapter)}
            labels = {"paddle_0": "you", "paddle_1": f"champion ({Path(str(versus)).stem})"}
            title = f"ggp: {env_id}, you against {champion.path.name} ({champion.env_id})"
    try:
        return keyboard.play(env, policies=policies, labels=labels, title=title, seed=seed, **loop)
    finally:
        env.close()
