"""The platformer's physics: a level's pymunk space and the player's movement through it.

The player is a pymunk body in a space of static boxes (the level's merged solid tiles and two
side walls). Each env step is ``SUBSTEPS`` pymunk steps; before each one the player's velocity
is steered through a force: acceleration towards a top speed, friction, skidding, and gravity
that is weaker while rising with jump held (so a longer press jumps higher). The rules that
decide what the movement means (stomps, coins, deaths) are in :mod:`ggp_envs.platformer.env`.

:func:`build_space` uses pymunk's public API; :func:`move_player`, the hot loop, calls
Chipmunk through :mod:`ggp_envs.platformer.chipmunk`. Units are pixels and seconds, y down.
"""

from __future__ import annotations

import math

import pymunk

from . import chipmunk
from .level import ROWS, TILE, Level

__all__ = ["add_player", "build_space", "move_player", "step_player"]

DT = 1.0 / 30.0  # seconds per env step
SUBSTEPS = 2  # pymunk steps per env step
GRAVITY = 2400.0  # px/s^2
GRAVITY_HELD = 640.0  # px/s^2 while rising with jump held: the longer it is held, the higher the jump
JUMP_SPEED = 320.0  # px/s upwards at take-off
MAX_FALL = 400.0  # px/s, terminal falling speed
WALK_SPEED = 90.0  # px/s, top speed walking
RUN_SPEED = 150.0  # px/s, top speed running
ACCEL_GROUND = 500.0  # px/s^2 towards the top speed on the ground
ACCEL_AIR = 350.0  # px/s^2 steering in the air
FRICTION = 600.0  # px/s^2 slowing down on the ground without input (or above the top speed)
SKID = 1000.0  # px/s^2 turning around on the ground
PLAYER_HW, PLAYER_HH = 6.0, 7.0  # half width and half height of the player's box


def build_space(level: Level) -> tuple[pymunk.Space, pymunk.Body, pymunk.Shape]:
    """The pymunk space of ``level``: static boxes for its merged solid tiles and the two side walls,
    and the player's body and box shape, as ``(space, body, shape)``."""
    space = pymunk.Space()
    space.gravity = (0.0, 0.0)  # gravity is applied by move_player (it depends on the jump button)
    space.collision_bias = pow(1.0 - 0.8, 60.0)  # push 80 % of an overlap out per 1/60 s
    right = level.cols * TILE
    boxes = [(c0 * TILE, r0 * TILE, c1 * TILE, r1 * TILE) for c0, r0, c1, r1 in level.rects]
    boxes += [(-TILE, -40 * TILE, 0, ROWS * TILE), (right, -40 * TILE, right + TILE, ROWS * TILE)]
    for x0, y0, x1, y1 in boxes:
        shape = pymunk.Poly(space.static_body, [(x0, y0), (x1, y0), (x1, y1), (x0, y1)])
        shape.friction = 0.0
        shape.elasticity = 0.0
        space.add(shape)
    return (space, *add_player(space))


def add_player(space: pymunk.Space) -> tuple[pymunk.Body, pymunk.Shape]:
    """A new player body and box shape in ``space``, as ``(body, shape)``.

    An episode's player is new in the level's space (the env removes the last one): the static
    boxes keep nothing of an episode, so the episode plays bit for bit as in a new space, for a
    third of the cost of building one.
    """
    body = pymunk.Body(1.0, math.inf)
    shape = pymunk.Poly.create_box(body, (2 * PLAYER_HW, 2 * PLAYER_HH))
    shape.friction = 0.0
    shape.elasticity = 0.0
    space.add(body, shape)
    return body, shape


def move_player(space: pymunk.Space, body: pymunk.Body, shape: pymunk.Shape, move: int, run: int, jump: int,
                on_ground: bool, jumping: bool) -> tuple[float, float, float, float, bool]:
    """One env step of the player (``SUBSTEPS`` pymunk steps) with the inputs ``move`` (-1, 0, 1),
    ``run`` and ``jump`` (0 or 1), from its ``on_ground`` and ``jumping`` (rising with jump held
    since take-off) at the start of the step.

    Returns ``(x, y, vx, vy, jumping)`` after the step. :func:`step_player` is the same step on
    the objects' C handles (what the env calls, with the handles asked for once).
    """
    return step_player(chipmunk.handles(space, body, shape), move, run, jump, on_ground, jumping)


# Per-substep constants of step_player: the same products move_player's arithmetic always made.
_DT = DT / SUBSTEPS
_INV_DT = 1.0 / _DT
_SKID_DT, _AIR_DT, _GROUND_DT, _FRICTION_DT = SKID * _DT, ACCEL_AIR * _DT, ACCEL_GROUND * _DT, FRICTION * _DT
_ZERO_DT = 0.0 * _DT
_GRAVITY_DT, _GRAVITY_HELD_DT = GRAVITY * _DT, GRAVITY_HELD * _DT
_velocity, _position, _set_force, _step = chipmunk.body_velocity, chipmunk.body_position, chipmunk.body_set_force, chipmunk.space_step
_drop_contacts = chipmunk.drop_contacts


def step_player(handles: tuple, move: int, run: int, jump: int, on_ground: bool,
                jumping: bool) -> tuple[float, float, float, float, bool]:
    """:func:`move_player` on ``handles`` (:func:`chipmunk.handles` of the space, body and shape).

    The hot loop: it calls Chipmunk directly (see the chipmunk module), the same functions
    pymunk's Body/Space properties call, without building a Vec2d per read. Each substep makes
    the same float operations in the same order as ever (approaching a target speed is
    ``min(v + a * dt, target)`` from below, ``max(v - a * dt, target)`` from above, the products
    ``a * dt`` made once at import), so the trajectories are bit for bit the same.
    """
    sp, bp, shp = handles
    # Re-adding the player drops the cached contacts, so a step depends only on position and
    # velocity: a pickled copy (whose contacts pymunk rebuilds inexactly) continues identically.
    _drop_contacts(sp, shp)
    target = move * (RUN_SPEED if run else WALK_SPEED)
    if move:
        # the acceleration * dt of the three cases: turning around, below the top speed, above it
        skid, below, above = (_SKID_DT, _GROUND_DT, _FRICTION_DT) if on_ground else (_AIR_DT, _AIR_DT, _ZERO_DT)
        top = abs(target)
    jump_now = bool(jump and on_ground)
    if jump_now:
        jumping = True
    elif jumping and not jump:
        jumping = False
    for _ in range(SUBSTEPS):
        v = _velocity(bp)
        vx, vy = v.x, v.y
        if move:
            if vx * move < 0.0:
                step = skid
            elif abs(vx) < top:
                step = below
            else:
                step = above
            if vx < target:
                nvx = vx + step
                if nvx > target:
                    nvx = target
            else:
                nvx = vx - step
                if nvx < target:
                    nvx = target
        elif on_ground:
            if vx < 0.0:
                nvx = vx + _FRICTION_DT
                if nvx > 0.0:
                    nvx = 0.0
            else:
                nvx = vx - _FRICTION_DT
                if nvx < 0.0:
                    nvx = 0.0
        else:
            nvx = vx
        if jump_now:
            nvy = -JUMP_SPEED
            jump_now = False
        else:
            if jumping and vy >= 0.0:
                jumping = False
            nvy = vy + (_GRAVITY_HELD_DT if jumping else _GRAVITY_DT)
            if nvy > MAX_FALL:
                nvy = MAX_FALL
        _set_force(bp, ((nvx - vx) * _INV_DT, (nvy - vy) * _INV_DT))
        _step(sp, _DT)
    p = _position(bp)
    v = _velocity(bp)
    return p.x, p.y, v.x, v.y, jumping
