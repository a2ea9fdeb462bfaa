"""``ggp/Platformer-v1`` and ``ggp/PlatformerGen-v1``: v0's game with no wall climbing and an observation
that sees a running jump ahead and which way each enemy walks.

The rules and physics are v0's (:mod:`ggp_envs.platformer.env`) but for what counts as a floor; the
observation's layout is :data:`ggp_envs.platformer.observation.V1`. The spec sheets are v0's
with the sections that differ written anew.
"""

from __future__ import annotations

import inspect
import re

from .env import PlatformerEnv
from .generated import PlatformerGenEnv
from .observation import SOLID_CODE, V1, heuristic, tile_at

__all__ = ["PlatformerGenV1Env", "PlatformerV1Env", "V1Rules", "heuristic", "tile_at"]


def _v0_rows(pattern: str) -> str:
    """The rows of v0's observation table (heading included) whose first cells match ``pattern``."""
    return "\n".join(line for line in inspect.cleandoc(PlatformerEnv.__doc__).splitlines() if re.match(pattern, line))


_OBSERVATION = """## Observation Space

``Box(low, high, (63,), float32)``. The tile window covers rows -3..+1 (above to below) and
columns -1..+8 (behind to ahead: a running jump spans about 7 tiles) around the tile holding the
player's centre. A cell is 0 empty, 1 solid, 0.5 coin, -1 deadly (spikes, or empty with no
solid tile anywhere below it: a pit). Outside the map left/right is solid, above is empty (or
-1 over a pit), below is -1. Enemies are the nearest two walking ones inside +-10 tiles
horizontally and +-8 tiles vertically, each with its velocity (an enemy starts walking either
way); absent ones read 0, 0, 0, 0.

{player_rows}
| 5-54 | tile_r{dr}_c{dc} | tile window, row-major: dr = -3..+1, dc = -1..+8 (``tile_r-3_c-1`` first) | -1 | 1 |
| 55 | enemy1_dx | nearest enemy's x minus the player's / 160 px | -1 | 1 |
| 56 | enemy1_dy | its y minus the player's / 128 px (positive = below) | -1 | 1 |
| 57 | enemy1_vx | its horizontal velocity / 33 px/s (an enemy's top speed; positive = walking right) | -1 | 1 |
| 58 | enemy1_present | 1 when an enemy is in view | 0 | 1 |
| 59-62 | enemy2_dx, enemy2_dy, enemy2_vx, enemy2_present | the second nearest enemy | -1 | 1 |""".replace(
    "{player_rows}", _v0_rows(r"\|(-+| index | [0-4] )\|"))

_HISTORY = """## Version History

- v1: no wall climbing, and a wider observation. In v0 a player falling against a wall's face
  counts as standing (the standing test reads the tile under the feet at the player's edge,
  which a push into the wall reaches), so pressing jump again climbs walls far higher than a
  jump (6 and 9 tiles, in the completability search). v1
  stands only on a solid tile whose tile above is not solid. The observation (63 entries) sees
  8 columns ahead instead of 5, and each observed enemy's velocity: an enemy walks either way
  from its random start, and a player without memory could not tell one walking towards it
  from one walking away. Physics, rules, rewards, levels and actions are v0's otherwise.
  (``start``, random standing spots, and ``stall_steps``, episodes cut without progress, came
  later to both versions without a new one: the defaults play as before.)
- v0: first version."""


def _v1_doc(doc: str, example: str) -> str:
    """``doc`` (a v0 spec sheet) with v1's Observation Space, Version History and Example."""
    doc = inspect.cleandoc(doc)
    sections = {"Observation Space": _OBSERVATION, "Version History": _HISTORY, "Example": example}
    for name, text in sections.items():
        start = doc.index(f"## {name}\n")
        end = doc.find("\n## ", start + 1)
        doc = doc[:start] + text + ("\n" + doc[end:] if end >= 0 else "\n")
    doc = re.sub(r"ggp/Platformer(Gen)?-v0", r"ggp/Platformer\1-v1", doc)
    return doc.replace("Box(low, high, (46,)", "Box(low, high, (63,)")


class V1Rules:
    """What v1 changes in v0's env classes (mixed in before them): the layout and what counts as a floor."""

    layout = V1
    observation_names = V1.names

    def _is_floor(self, cell: int) -> bool:
        """v1's floor: a solid tile whose tile above is not solid (a wall's face is not a floor)."""
        codes = self._codes
        return codes[cell] == SOLID_CODE and (cell < self._pw or codes[cell - self._pw] != SOLID_CODE)


class PlatformerV1Env(V1Rules, PlatformerEnv):
    __doc__ = _v1_doc(PlatformerEnv.__doc__, """## Example

>>> import gymnasium as gym
>>> import ggp_envs
>>> env = gym.make("ggp/Platformer-v1", level=1)
>>> obs, info = env.reset(seed=0)
>>> obs.shape, info["level"], info["flag"]
((63,), 1, False)""")


class PlatformerGenV1Env(V1Rules, PlatformerGenEnv):
    __doc__ = _v1_doc(PlatformerGenEnv.__doc__, """## Example

>>> import gymnasium as gym
>>> import ggp_envs
>>> env = gym.make("ggp/PlatformerGen-v1", num_levels=10, difficulty="easy")
>>> obs, info = env.reset(seed=0)
>>> obs.shape, 0 <= info["level"] < 10
((63,), True)""")

    proof_env = PlatformerV1Env  # levels proven completable by v1's rules
