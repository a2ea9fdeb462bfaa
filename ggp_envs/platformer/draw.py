"""Pictures of the platformer, drawn with pygame primitives (no sprite files).

:func:`paint_level` paints a whole level's static scenery once onto a wide Surface; the env blits
the visible window of it every frame and draws the moving things on top with the other functions.
"""

from __future__ import annotations

from .level import ROWS, SOLID, TILE, Level

SKY = (107, 140, 255)
HILL = (80, 170, 70)
CLOUD = (245, 245, 255)
GROUND = (184, 96, 40)
GROUND_DARK = (120, 60, 24)
GRASS = (60, 180, 60)
BRICK = (170, 70, 40)
MORTAR = (90, 40, 20)
HARD = (200, 150, 90)
HARD_DARK = (130, 90, 50)
PIPE = (40, 170, 60)
PIPE_DARK = (20, 100, 30)
PIPE_LIGHT = (140, 230, 140)
USED_BLOCK = (140, 100, 70)
QBLOCK = (240, 180, 40)
COIN = (250, 210, 40)
COIN_DARK = (190, 140, 20)
SPIKE = (200, 200, 210)
ENEMY = (150, 80, 30)
ENEMY_FEET = (60, 30, 10)
PLAYER_RED = (220, 40, 30)
PLAYER_BLUE = (40, 60, 200)
SKIN = (250, 200, 150)


def paint_level(pygame, level: Level):
    """The level's sky, scenery, tiles, spikes and flag on one ``(cols*TILE, ROWS*TILE)`` Surface."""
    width, height = level.cols * TILE, ROWS * TILE
    surf = pygame.Surface((width, height))
    surf.fill(SKY)
    draw = pygame.draw
    for x in range(40, width, 384):  # hills and clouds: fixed scenery
        draw.ellipse(surf, HILL, (x, height - 2 * TILE - 40, 120, 80))
        draw.ellipse(surf, CLOUD, (x + 150, 30, 56, 22))
        draw.ellipse(surf, CLOUD, (x + 170, 20, 50, 24))
    grid = level.grid
    for r, line in enumerate(grid):
        for c, ch in enumerate(line):
            x, y = c * TILE, r * TILE
            above = grid[r - 1][c] if r > 0 else "."
            if ch == "X":
                draw.rect(surf, GROUND, (x, y, TILE, TILE))
                draw.rect(surf, GROUND_DARK, (x, y, TILE, TILE), 1)
                if above not in SOLID:
                    draw.rect(surf, GRASS, (x, y, TILE, 4))
            elif ch == "B":
                draw.rect(surf, BRICK, (x, y, TILE, TILE))
                draw.line(surf, MORTAR, (x, y + 7), (x + TILE - 1, y + 7))
                draw.line(surf, MORTAR, (x, y + TILE - 1), (x + TILE - 1, y + TILE - 1))
                draw.line(surf, MORTAR, (x + 7, y), (x + 7, y + 7))
                draw.line(surf, MORTAR, (x + 3, y + 8), (x + 3, y + TILE - 1))
                draw.line(surf, MORTAR, (x + 12, y + 8), (x + 12, y + TILE - 1))
            elif ch == "H":
                draw.rect(surf, HARD, (x, y, TILE, TILE))
                draw.rect(surf, HARD_DARK, (x, y, TILE, TILE), 2)
            elif ch == "P":
                left = c == 0 or line[c - 1] != "P"
                draw.rect(surf, PIPE, (x, y, TILE, TILE))
                edge = x if left else x + TILE - 1
                draw.line(surf, PIPE_DARK, (edge, y), (edge, y + TILE - 1), 2)
                if left:
                    draw.line(surf, PIPE_LIGHT, (x + 4, y), (x + 4, y + TILE - 1), 2)
                if above != "P":  # the pipe's rim
                    draw.rect(surf, PIPE, (x - (1 if left else 0), y, TILE + 1, 6))
                    draw.rect(surf, PIPE_DARK, (x - (1 if left else 0), y, TILE + 1, 6), 1)
            elif ch == "?":  # the used look; an unbumped block is drawn over it each frame
                draw.rect(surf, USED_BLOCK, (x, y, TILE, TILE))
                draw.rect(surf, MORTAR, (x, y, TILE, TILE), 1)
            elif ch == "^":
                for k in range(2):
                    x0 = x + k * 8
                    draw.polygon(surf, SPIKE, [(x0, y + TILE), (x0 + 4, y + 6), (x0 + 8, y + TILE)])
    fr, fc = level.flag
    ground = fr
    while ground < ROWS and grid[ground][fc] not in SOLID:
        ground += 1
    px = fc * TILE + TILE // 2
    draw.line(surf, (220, 220, 220), (px, fr * TILE + 4), (px, ground * TILE), 2)
    draw.circle(surf, (40, 160, 40), (px, fr * TILE + 3), 3)
    draw.polygon(surf, (250, 250, 250), [(px - 1, fr * TILE + 8), (px - 15, fr * TILE + 14), (px - 1, fr * TILE + 20)])
    draw.rect(surf, HARD_DARK, (px - 6, ground * TILE - 6, 12, 6))
    return surf


def draw_coin(pygame, surf, x: int, y: int) -> None:
    pygame.draw.ellipse(surf, COIN, (x + 4, y + 2, 8, 12))
    pygame.draw.ellipse(surf, COIN_DARK, (x + 4, y + 2, 8, 12), 1)


def draw_block(pygame, surf, x: int, y: int) -> None:
    """An unbumped question block at tile position (x, y) in screen pixels."""
    pygame.draw.rect(surf, QBLOCK, (x, y, TILE, TILE))
    pygame.draw.rect(surf, MORTAR, (x, y, TILE, TILE), 1)
    hook = [(x + 5, y + 5), (x + 7, y + 3), (x + 10, y + 4), (x + 10, y + 7), (x + 8, y + 9), (x + 8, y + 10)]
    pygame.draw.lines(surf, MORTAR, False, hook, 2)
    pygame.draw.rect(surf, MORTAR, (x + 7, y + 12, 2, 2))


def draw_enemy(pygame, surf, cx: int, cy: int, half: int, squashed: bool, step: int) -> None:
    """A walking mushroom-like enemy centred at (cx, cy); flat when stomped."""
    draw = pygame.draw
    if squashed:
        draw.ellipse(surf, ENEMY, (cx - half, cy + half - 5, 2 * half, 5))
        return
    draw.ellipse(surf, ENEMY, (cx - half, cy - half, 2 * half, 2 * half - 3))
    foot = 2 if (step // 4) % 2 else -2
    draw.ellipse(surf, ENEMY_FEET, (cx - half + foot, cy + half - 5, 7, 5))
    draw.ellipse(surf, ENEMY_FEET, (cx + half - 7 - foot, cy + half - 5, 7, 5))
    draw.rect(surf, (255, 255, 255), (cx - 5, cy - 3, 3, 4))
    draw.rect(surf, (255, 255, 255), (cx + 2, cy - 3, 3, 4))
    draw.rect(surf, (0, 0, 0), (cx - 4, cy - 2, 2, 3))
    draw.rect(surf, (0, 0, 0), (cx + 3, cy - 2, 2, 3))


def draw_player(pygame, surf, cx: int, cy: int, hw: int, hh: int, facing: int, dead: bool) -> None:
    """The player centred at (cx, cy): cap, face, shirt, overalls."""
    draw = pygame.draw
    left, top = cx - hw, cy - hh
    w, h = 2 * hw, 2 * hh
    draw.rect(surf, PLAYER_RED, (left, top, w, 3))  # cap
    draw.rect(surf, PLAYER_RED, (left + (w - 3 if facing > 0 else -1), top + 2, 4, 2))  # visor
    draw.rect(surf, SKIN, (left + 1, top + 3, w - 2, 4))  # face
    eye_x = cx + (2 if facing > 0 else -3)
    draw.rect(surf, (0, 0, 0), (eye_x, top + 4, 1 if not dead else 2, 2))
    draw.rect(surf, PLAYER_RED, (left, top + 7, w, 3))  # shirt
    draw.rect(surf, PLAYER_BLUE, (left + 1, top + 9, w - 2, h - 9))  # overalls
    draw.rect(surf, (90, 50, 20), (left, top + h - 2, 5, 2))  # shoes
    draw.rect(surf, (90, 50, 20), (left + w - 5, top + h - 2, 5, 2))
