"""Double pole balancing: keep two poles of different lengths upright on one cart (Wieland 1991).

The benchmark of the neuroevolution literature (Gomez & Miikkulainen 1997/1999, Stanley &
Miikkulainen 2002 section 4.2, Igel 2003), with and without the velocities in the observation.
The rules are plain float arithmetic: :func:`accelerations` holds Wieland's equations of motion,
:func:`rk4_step` integrates them, and :meth:`DoublePoleEnv.step` takes ``SUBSTEPS`` of them per
step; both ids are the one :class:`DoublePoleEnv` (``velocities=False`` hides the velocities).
The six state variables are public attributes and :meth:`DoublePoleEnv.load_state` sets them.
:func:`heuristic` is a scripted player that reads only the observation.
"""

from __future__ import annotations

import math

import numpy as np
from gymnasium import spaces

from ggp_envs._base import GameEnv
from ggp_envs.canvas import load_pygame
from ggp_envs.keys import key_bindings

__all__ = ["DoublePoleEnv", "accelerations", "derivatives", "heuristic", "rk4_step"]

# The published constants (SI units), as the classic benchmark code uses them; see "Sources" in
# the class docstring. Angles are from the vertical, positive to the right (the +x side).
GRAVITY = -9.8  #: m/s^2; negative in Wieland's sign convention, which makes upright unstable
CART_MASS = 1.0  #: kg
POLE1_MASS = 0.1  #: kg, the long pole
POLE1_HALF_LENGTH = 0.5  #: m, hinge to centre of mass (the pole is 1 m long)
POLE2_MASS = 0.01  #: kg, the short pole
POLE2_HALF_LENGTH = 0.05  #: m (the pole is 0.1 m long)
FORCE_MAG = 10.0  #: N, the largest force on the cart (action 1 = +10 N, -1 = -10 N)
CART_FRICTION = 0.0005  #: cart-track friction coefficient (mu_c)
POLE_FRICTION = 0.000002  #: pole-hinge friction coefficient (mu_p), both poles
TAU = 0.01  #: s, one Runge-Kutta integration step
SUBSTEPS = 2  #: integration steps per env step (the state is observed every 0.02 s)
TRACK_LIMIT = 2.4  #: m, the cart fails beyond +-2.4 m from the centre
FAILURE_ANGLE = 0.628329  #: rad (36 degrees as the benchmark code writes it), either pole beyond fails
START_ANGLE = 0.07  #: rad, the long pole's starting angle (about 4.01 degrees); all else starts at 0

#: Half-widths of the random start (``random_start=True``): uniform in +-these for x, x_dot, theta1,
#: theta1_dot, the box of the generalization test (Gruau et al. 1996; Stanley & Miikkulainen 2002):
#: 2.16 m, 1.35 m/s, 3.6 degrees, 8.6 degrees/s. The short pole starts upright at rest.
RANDOM_START = (2.16, 1.35, 0.06283152, 0.15009752)

GRUAU_STEPS = 1000  #: length of the trial Gruau et al.'s fitness scores
GRUAU_WINDOW = 100  #: steps of the oscillation (jiggle) sum
GRUAU_MIN_JIGGLE = 1e-9  #: floor of the jiggle sum in Gruau's fitness (0 only if put exactly at rest upright)

# Wieland's equations with the constants folded in (per pole i: m_i l_i, mu_p / (m_i l_i), 3/4 m_i, 3 / (4 l_i)).
_ML1 = POLE1_MASS * POLE1_HALF_LENGTH
_ML2 = POLE2_MASS * POLE2_HALF_LENGTH
_MU1 = POLE_FRICTION / _ML1
_MU2 = POLE_FRICTION / _ML2
_QM1 = 0.75 * POLE1_MASS
_QM2 = 0.75 * POLE2_MASS
_QL1 = 0.75 / POLE1_HALF_LENGTH
_QL2 = 0.75 / POLE2_HALF_LENGTH
_HALF_TAU = 0.5 * TAU
_SIXTH_TAU = TAU / 6.0

# Window geometry (drawing only).
_PX_PER_M = 125  # the track (4.8 m) spans 600 px
_TRACK_Y = 220  # px, the track's line
_CART_W, _CART_H = 60, 24


def accelerations(x_dot: float, theta1: float, theta1_dot: float, theta2: float, theta2_dot: float, force: float):
    """Wieland's equations of motion: ``(x_ddot, theta1_ddot, theta2_ddot)`` under ``force`` (N).

    With ``F~_i = m_i l_i theta_i_dot**2 sin(theta_i) + 3/4 m_i cos(theta_i) (mu_p theta_i_dot / (m_i l_i) + g sin(theta_i))``
    and ``m~_i = m_i (1 - 3/4 cos(theta_i)**2)`` (``l_i`` the half-length):

    - ``x_ddot = (force - mu_c sgn(x_dot) + F~_1 + F~_2) / (M + m~_1 + m~_2)``
    - ``theta_i_ddot = -3 / (4 l_i) (x_ddot cos(theta_i) + g sin(theta_i) + mu_p theta_i_dot / (m_i l_i))``

    (the cart's position does not enter: it is passed on by :func:`derivatives`).
    """
    c1 = math.cos(theta1)
    s1 = math.sin(theta1)
    c2 = math.cos(theta2)
    s2 = math.sin(theta2)
    gs1 = GRAVITY * s1
    gs2 = GRAVITY * s2
    h1 = _MU1 * theta1_dot
    h2 = _MU2 * theta2_dot
    if x_dot > 0.0:
        force -= CART_FRICTION
    elif x_dot < 0.0:
        force += CART_FRICTION
    fi = _ML1 * theta1_dot * theta1_dot * s1 + _QM1 * c1 * (h1 + gs1) + _ML2 * theta2_dot * theta2_dot * s2 + _QM2 * c2 * (h2 + gs2)
    mi = CART_MASS + POLE1_MASS + POLE2_MASS - _QM1 * c1 * c1 - _QM2 * c2 * c2
    x_ddot = (force + fi) / mi
    return x_ddot, -_QL1 * (x_ddot * c1 + gs1 + h1), -_QL2 * (x_ddot * c2 + gs2 + h2)


def derivatives(state, force: float) -> tuple[float, ...]:
    """The time derivative of ``state = (x, x_dot, theta1, theta1_dot, theta2, theta2_dot)`` under ``force`` (N)."""
    _, xd, t1, t1d, t2, t2d = state
    xdd, t1dd, t2dd = accelerations(xd, t1, t1d, t2, t2d, force)
    return xd, xdd, t1d, t1dd, t2d, t2dd


def rk4_step(state, force: float) -> tuple[float, ...]:
    """``state`` (6 floats, as in :func:`derivatives`) after one classic 4th-order Runge-Kutta step of ``TAU`` s.

    The force is held constant over the step.
    """
    x, xd, t1, t1d, t2, t2d = state
    h, h6 = _HALF_TAU, _SIXTH_TAU
    a1, b1, c1 = accelerations(xd, t1, t1d, t2, t2d, force)
    xd2, t1d2, t2d2 = xd + h * a1, t1d + h * b1, t2d + h * c1
    a2, b2, c2 = accelerations(xd2, t1 + h * t1d, t1d2, t2 + h * t2d, t2d2, force)
    xd3, t1d3, t2d3 = xd + h * a2, t1d + h * b2, t2d + h * c2
    a3, b3, c3 = accelerations(xd3, t1 + h * t1d2, t1d3, t2 + h * t2d2, t2d3, force)
    xd4, t1d4, t2d4 = xd + TAU * a3, t1d + TAU * b3, t2d + TAU * c3
    a4, b4, c4 = accelerations(xd4, t1 + TAU * t1d3, t1d4, t2 + TAU * t2d3, t2d4, force)
    return (
        x + h6 * (xd + 2.0 * (xd2 + xd3) + xd4),
        xd + h6 * (a1 + 2.0 * (a2 + a3) + a4),
        t1 + h6 * (t1d + 2.0 * (t1d2 + t1d3) + t1d4),
        t1d + h6 * (b1 + 2.0 * (b2 + b3) + b4),
        t2 + h6 * (t2d + 2.0 * (t2d2 + t2d3) + t2d4),
        t2d + h6 * (c1 + 2.0 * (c2 + c3) + c4),
    )


#: The observation, declared once: ``(name, meaning, state index, scale, bound)``; an entry is
#: ``state[index] / scale`` clipped to ``[-bound, bound]``. The scales are the literature's (NEAT's and
#: Heidrich-Meisner & Igel's inputs: x / 4.8, angles / 0.52, velocities / 2). The bounds hold with a
#: margin on every non-terminal state (see "Observation Space"); the clip only ever acts on the state
#: that ends an episode and on states put in with :meth:`DoublePoleEnv.load_state`.
OBSERVATION = (
    ("cart_x", "cart position / 4.8 m (0 = track centre, +-0.5 = the track's ends)", 0, 4.8, 0.5),
    ("cart_v", "cart velocity / 2 m/s", 1, 2.0, 6.0),
    ("pole1_angle", "long pole's angle from vertical / 0.52 rad (+ = leaning to +x)", 2, 0.52, 1.21),
    ("pole1_v", "long pole's angular velocity / 2 rad/s", 3, 2.0, 5.0),
    ("pole2_angle", "short pole's angle from vertical / 0.52 rad", 4, 0.52, 1.21),
    ("pole2_v", "short pole's angular velocity / 2 rad/s", 5, 2.0, 15.0),
)
VELOCITY_ENTRIES = (1, 3, 5)  #: the entries of ``OBSERVATION`` that ``velocities=False`` leaves out


class DoublePoleEnv(GameEnv):
    """Balance a long and a short pole on one cart by pushing it left and right (double pole balancing).

    ## Description

    A cart of 1 kg runs on a 4.8 m track; two poles stand on it on hinges, a long one
    (1 m, 0.1 kg) and a short one (0.1 m, 0.01 kg). Each step a force of up to 10 N pushes the cart.
    The physics is Wieland's (1991) equations of motion for two poles on a cart, with cart-track
    friction 0.0005 and pole-hinge friction 0.000002 and gravity -9.8 m/s^2 in his sign convention
    (:func:`accelerations`), integrated with 4th-order Runge-Kutta steps of 0.01 s, two per env step,
    so one step is 0.02 s of simulated time. Because the poles differ in length they respond
    differently to the same force, which is what makes balancing both possible and hard; the short
    pole falls within half a second when nothing is done. ``velocities=False`` is the non-Markovian
    task: the observation holds only positions, so a controller must infer the velocities (a
    recurrent network). The rules are the same; the three observed entries are those of the
    velocity observation on the same state.

    ## Action Space

    ``Box(-1, 1, (1,), float32)``: the force on the cart is ``10 N * action`` (+ pushes to +x).
    A sigmoid output ``o`` in [0, 1] scaled linearly to the bounds (as ggp's networks do) gives
    ``10 * (2 o - 1)`` N, the literature's force. Values outside [-1, 1] are clipped (as Gymnasium's
    continuous-control games do); plain numbers, numpy scalars and one-element arrays are accepted,
    anything else (NaN, infinity, strings, longer arrays) raises ``ValueError``.

    ## Observation Space

    ``Box(low, high, (6,), float32)``, or ``(3,)`` with ``velocities=False`` (entries 0, 2, 4 only:
    ``cart_x``, ``pole1_angle``, ``pole2_angle``). Each entry is a state variable divided by the
    literature's scale (NEAT's and Heidrich-Meisner & Igel's network inputs) and clipped to its bound:

    | index | name        | meaning                                                            | min   | max  |
    |-------|-------------|--------------------------------------------------------------------|-------|------|
    | 0     | cart_x      | cart position / 4.8 m (0 = track centre, +-0.5 = the track's ends) | -0.5  | 0.5  |
    | 1     | cart_v      | cart velocity / 2 m/s                                              | -6    | 6    |
    | 2     | pole1_angle | long pole's angle from vertical / 0.52 rad (+ = leaning to +x)     | -1.21 | 1.21 |
    | 3     | pole1_v     | long pole's angular velocity / 2 rad/s                             | -5    | 5    |
    | 4     | pole2_angle | short pole's angle from vertical / 0.52 rad                        | -1.21 | 1.21 |
    | 5     | pole2_v     | short pole's angular velocity / 2 rad/s                            | -15   | 15   |

    On every state reached from ``reset`` short of failing, the positions are inside their bounds
    by the rules (2.4 / 4.8 = 0.5, 0.628329 / 0.52 = 1.2083) and the velocities well inside theirs:
    a velocity builds up only while its coordinate crosses its allowed range in one direction, and
    the accelerations there are bounded (|x_ddot| < 11.6 m/s^2, |theta1_ddot| < 21 and
    |theta2_ddot| < 226 rad/s^2 while |theta1_dot| < 9 and |theta2_dot| < 27 rad/s), so
    |x_dot| < 10.7 m/s (the random start's 1.35 included), |theta1_dot| < 7.3 and
    |theta2_dot| < 24 rad/s; random and bang-bang play stay below 2.7, 3.5 and 17. The clip acts
    only on the failing step's observation and on states put in with :meth:`load_state`.

    ## Rewards

    +1 for every step after which both poles are within 36 degrees of vertical and the cart on the
    track, 0 for the step that fails, so the return counts the balanced steps (0.02 s each).
    ``info["score"]`` is that count, ``info["steps"]`` the steps taken. ``info["gruau_fitness"]``
    and ``info["jiggle"]`` are Gruau et al.'s fitness of the first 1,000 steps (see "Fitness").

    ## Starting State

    The long pole at 0.07 rad (about 4.01 degrees), everything else 0, as in the benchmark code;
    nothing is random. With ``random_start=True``, x, x_dot, theta1 and theta1_dot are drawn from
    ``self.np_random`` uniformly in +-2.16 m, +-1.35 m/s, +-0.0628 rad (3.6 degrees) and +-0.150 rad/s
    (8.6 degrees/s), the box of the literature's generalization test, with the short pole upright at
    rest.

    ## Episode End

    ``terminated`` when the cart leaves the track (|x| > 2.4 m) or either pole leans more than
    36 degrees (|theta| > 0.628329 rad). There is no internal truncation; the registered ids truncate
    after 100,000 steps (33 minutes of simulated time), the literature's test of a solution, so a
    return of 100,000 (the ``reward_threshold``) means solved.

    ## Arguments

    - ``velocities`` (bool, default True): observe the velocities (the Markovian task,
      ``ggp/DoublePole-v0``) or only positions (``ggp/DoublePoleNoVel-v0``).
    - ``random_start`` (bool, default False): draw the start from ``self.np_random`` (see "Starting State").
    - ``render_mode`` (None, ``"human"`` or ``"rgb_array"``).

    Anything else raises ``ValueError`` naming the argument.

    ## Fitness

    For the task without velocities the literature (Gruau, Whitley & Pyeatt 1996; Stanley &
    Miikkulainen 2002) scores a 1,000-step trial so that networks which balance by shaking the
    cart score low: ``F = 0.1 f1 + 0.9 f2`` with ``f1 = t / 1000`` and ``f2 = 0.75 / J`` if
    ``t >= 100`` else 0, where ``t`` is the number of steps balanced in the trial and ``J`` the sum of
    ``|x| + |x_dot| + |theta1| + |theta1_dot|`` (raw state, SI units) over the last 100 balanced
    steps (floored at 1e-9: it is 0 only for a state put exactly at rest upright). Here the trial
    is the episode's first 1,000 steps: after every step ``info["jiggle"]`` is ``J`` over the (up
    to) 100 latest balanced steps among the first 1,000 and ``info["gruau_fitness"]`` is ``F`` with
    ``t = min(score, 1000)``, both frozen from step 1,000 on, so they are right at the end of any
    episode: train on them with ``max_episode_steps=1000`` and ``--fitness-key gruau_fitness``.
    (Stanley's code sums 101 states and simulates on after a failure; this follows the paper's
    definition, as Shark's ``GruauPole`` does.) The literature then counts a network as a solution
    when it balances 100,000 steps and at least 200 of the 625 generalization starts for 1,000 steps.

    ## State

    Public floats ``x``, ``x_dot``, ``theta1``, ``theta1_dot``, ``theta2``, ``theta2_dot`` (m, m/s, rad,
    rad/s; ``state`` is the tuple of them), ``steps`` and ``score`` (ints), ``done``, and the fitness
    record ``jiggle`` and ``gruau_fitness``. :meth:`load_state` starts a new trial from a given state.

    ## Sources

    Equations: A. Wieland, "Evolving neural network controllers for unstable systems" (IJCNN 1991),
    the form the ESP and NEAT papers use (checked here by the cart-and-two-rods momentum and energy
    balance they satisfy, see tests/envs/test_double_pole.py). Constants,
    the integration (RK4, 0.01 s, two steps per observation), the failure test, the 0.07 rad start
    and the input scaling checked against three public implementations of the benchmark: Stanley's
    NEAT C++ ``CartPole`` (experiments.cpp, "Faustino Gomez wrote this physics code"), the
    ``dpole_integrate.hpp`` of neat-python's old double-pole example, and Shark's ``DoublePole.h`` /
    ``GruauPole.h`` (after Heidrich-Meisner & Igel 2009: fitness and generalization grid). Stanley's
    code declares the cart friction but does not apply it (neat-python's copy leaves it out); Shark
    applies it, as Wieland's equations do, and so does this (0.0005 N against 10 N: it hardly
    matters). No code was copied.

    ## Keyboard

    Left or A pushes the cart left with the full 10 N, Right or D right, no key no force
    (:meth:`get_keys_to_action`, ``keyboard_noop = [0.0]``). By hand it is very hard.

    ## Version History

    - v0: first version.

    ## Example

    >>> import gymnasium as gym
    >>> import ggp_envs
    >>> env = gym.make("ggp/DoublePoleNoVel-v0")
    >>> obs, info = env.reset(seed=0)
    >>> obs.shape, round(float(obs[1]) * 0.52, 4)
    ((3,), 0.07)
    >>> obs, reward, terminated, truncated, info = env.step([0.0])
    >>> reward, info["score"], info["steps"]
    (1.0, 1, 1)
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 50}
    width = 640
    height = 280
    action_names = ("force",)
    keyboard_noop = np.zeros(1, dtype=np.float32)
    keyboard_help = "Left or A: push the cart left, Right or D: push it right"

    def get_keys_to_action(self) -> dict[tuple[int, ...], np.ndarray]:
        """Keyboard play (:func:`gymnasium.utils.play.play` with ``noop=np.zeros(1, np.float32)``,
        ``ggp play``): Left or A pushes the cart left with the full force, Right or D right; no key, no force."""
        left, right = np.full(1, -1.0, np.float32), np.full(1, 1.0, np.float32)
        return key_bindings((left, ["LEFT", "a"]), (right, ["RIGHT", "d"]))

    def __init__(self, velocities: bool = True, random_start: bool = False, render_mode: str | None = None):
        super().__init__(render_mode=render_mode)
        for name, value in (("velocities", velocities), ("random_start", random_start)):
            if not isinstance(value, (bool, np.bool_)):
                raise ValueError(f"invalid {name}={value!r}: expected True or False")
        self.velocities = bool(velocities)
        self.random_start = bool(random_start)
        entries = [e for i, e in enumerate(OBSERVATION) if self.velocities or i not in VELOCITY_ENTRIES]
        self.observation_names = tuple(e[0] for e in entries)
        bounds = np.array([e[4] for e in entries], dtype=np.float32)
        self.observation_space = spaces.Box(low=-bounds, high=bounds, dtype=np.float32)
        self.action_space = spaces.Box(low=-1.0, high=1.0, shape=(1,), dtype=np.float32)
        self._entries = tuple((e[2], 1.0 / e[3], float(e[4])) for e in entries)  # (state index, 1 / scale, bound)

        # State (set by reset).
        self.x = self.x_dot = self.theta1 = self.theta1_dot = self.theta2 = self.theta2_dot = 0.0
        self.steps = 0
        self.score = 0
        self.done = False
        self.jiggle = 0.0
        self.gruau_fitness = 0.0
        self._window = [0.0] * GRUAU_WINDOW  # |x| + |x_dot| + |theta1| + |theta1_dot| of balanced steps, by score % 100
        self._obs = None

    # -------------------------------------------------------------------- rules
    @property
    def state(self) -> tuple[float, float, float, float, float, float]:
        """``(x, x_dot, theta1, theta1_dot, theta2, theta2_dot)``."""
        return self.x, self.x_dot, self.theta1, self.theta1_dot, self.theta2, self.theta2_dot

    def observation(self) -> np.ndarray:
        """The observation of the current state (a new float32 array)."""
        s = self.state
        out = []
        for i, inv, bound in self._entries:
            v = s[i] * inv
            out.append(bound if v > bound else (-bound if v < -bound else v))
        return np.array(out, dtype=np.float32)

    def _info(self) -> dict:
        return {"score": self.score, "steps": self.steps, "gruau_fitness": self.gruau_fitness, "jiggle": self.jiggle}

    def _start(self, state) -> None:
        self.x, self.x_dot, self.theta1, self.theta1_dot, self.theta2, self.theta2_dot = (float(v) for v in state)
        self.steps = 0
        self.score = 0
        self.done = False
        self.jiggle = 0.0
        self.gruau_fitness = 0.0
        self._window = [0.0] * GRUAU_WINDOW
        self._obs = self.observation()

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed, options=options)
        if self.random_start:
            u = self.np_random.uniform(-1.0, 1.0, 4).tolist()
            self._start([a * b for a, b in zip(u, RANDOM_START)] + [0.0, 0.0])
        else:
            self._start((0.0, 0.0, START_ANGLE, 0.0, 0.0, 0.0))
        if self.render_mode == "human":
            self.render()
        return self._obs, self._info()

    def _force(self, action) -> float:
        """The force in N of ``action`` (clipped to [-1, 1]); ValueError if it is not one finite number."""
        a = None
        if type(action) is np.ndarray:
            if action.size == 1 and action.dtype.kind in "fiu":
                a = float(action.reshape(-1)[0])
        elif type(action) is float or type(action) is int or isinstance(action, (np.floating, np.integer)):
            a = float(action)
        elif isinstance(action, (list, tuple)) and len(action) == 1 and type(action[0]) in (float, int):
            a = float(action[0])
        if a is None or not math.isfinite(a):
            raise ValueError(
                f"invalid action {action!r} for {type(self).__name__}: expected one finite number in "
                f"{self.action_space} (the force is 10 N * action; -1 pushes to -x, 1 to +x)"
            )
        return FORCE_MAG * (-1.0 if a < -1.0 else (1.0 if a > 1.0 else a))

    def step(self, action):
        force = self._force(action)
        if self.done:
            return self._finished_step(self._obs, True, False, self._info())
        s = self.state
        for _ in range(SUBSTEPS):
            s = rk4_step(s, force)
        x, x_dot, t1, t1_dot, t2, t2_dot = s
        self.x, self.x_dot, self.theta1, self.theta1_dot, self.theta2, self.theta2_dot = s
        self.steps += 1
        if -TRACK_LIMIT <= x <= TRACK_LIMIT and -FAILURE_ANGLE <= t1 <= FAILURE_ANGLE and -FAILURE_ANGLE <= t2 <= FAILURE_ANGLE:
            reward = 1.0
            self.score += 1
            if self.score <= GRUAU_STEPS:  # Gruau's fitness of the first 1,000 steps (frozen afterwards)
                window = self._window
                window[self.score % GRUAU_WINDOW] = abs(x) + abs(x_dot) + abs(t1) + abs(t1_dot)
                self.jiggle = jiggle = sum(window)
                fitness = 0.1 * self.score / GRUAU_STEPS
                if self.score >= GRUAU_WINDOW:
                    fitness += 0.9 * 0.75 / (jiggle if jiggle > GRUAU_MIN_JIGGLE else GRUAU_MIN_JIGGLE)
                self.gruau_fitness = fitness
        else:
            reward = 0.0
            self.done = True
        self._obs = self.observation()
        if self.render_mode == "human":
            self.render()
        return self._obs, reward, self.done, False, self._info()

    def load_state(self, x: float, x_dot: float, theta1: float, theta1_dot: float, theta2: float = 0.0, theta2_dot: float = 0.0) -> None:
        """Start a new trial from the given state (m, m/s, rad, rad/s): ``steps``, ``score`` and the
        fitness record restart at 0, the generator is kept. Use it after ``reset`` for a chosen
        start, e.g. the 625 starts of the generalization test. A failed state raises ``ValueError``."""
        if not (abs(x) <= TRACK_LIMIT and abs(theta1) <= FAILURE_ANGLE and abs(theta2) <= FAILURE_ANGLE):
            raise ValueError(
                f"invalid state x={x}, theta1={theta1}, theta2={theta2}: expected |x| <= {TRACK_LIMIT} and |theta1|, |theta2| <= {FAILURE_ANGLE}"
            )
        self._start((x, x_dot, theta1, theta1_dot, theta2, theta2_dot))
        self._resume(None)

    # ---------------------------------------------------------------- rendering
    def _to_px(self, x: float) -> float:
        return self.width / 2 + x * _PX_PER_M

    def _background(self, pygame):
        surface = pygame.Surface((self.width, self.height))
        surface.fill((245, 245, 240))
        left, right = self._to_px(-TRACK_LIMIT), self._to_px(TRACK_LIMIT)
        pygame.draw.rect(surface, (225, 225, 215), (0, _TRACK_Y, self.width, self.height - _TRACK_Y))
        pygame.draw.line(surface, (90, 90, 90), (left, _TRACK_Y), (right, _TRACK_Y), 3)
        for end in (left, right):
            pygame.draw.rect(surface, (170, 60, 60), (end - 3, _TRACK_Y - 18, 6, 22))
        for m in range(-2, 3):  # a tick every metre
            pygame.draw.line(surface, (150, 150, 150), (self._to_px(m), _TRACK_Y + 4), (self._to_px(m), _TRACK_Y + 10), 1)
        return surface

    def _draw(self, canvas) -> None:
        pygame = load_pygame()
        surface = canvas.surface
        surface.blit(canvas.cached("background", lambda: self._background(pygame)), (0, 0))
        cx = self._to_px(self.x)
        top = _TRACK_Y - 6 - _CART_H
        pygame.draw.rect(surface, (60, 90, 150), (int(cx - _CART_W / 2), top, _CART_W, _CART_H), border_radius=4)
        for wx in (cx - 18, cx + 18):
            pygame.draw.circle(surface, (40, 40, 40), (int(wx), _TRACK_Y - 5), 5)
        # The poles share one hinge in the model; they are drawn side by side so both stay visible.
        for dx, theta, half, color in (
            (-8, self.theta1, POLE1_HALF_LENGTH, (205, 140, 60)),
            (8, self.theta2, POLE2_HALF_LENGTH, (190, 60, 60)),
        ):
            length = 2 * half * _PX_PER_M
            hx, hy = cx + dx, top
            pygame.draw.line(surface, color, (hx, hy), (hx + length * math.sin(theta), hy - length * math.cos(theta)), 6)
            pygame.draw.circle(surface, (30, 30, 30), (int(hx), hy), 4)
        canvas.text(f"step {self.steps}   t = {self.steps * SUBSTEPS * TAU:.2f} s", (10, 10), 22, (40, 40, 40))
        if self.done:
            canvas.text("fallen", (10, 32), 22, (170, 40, 40))


#: The scripted player's gains, on the observation entries (action = -gains . obs, clipped):
#: with velocities, a linear-quadratic regulator of the step linearised about upright at rest
#: (Q = I, R = 1 in observation units; computed once offline by iterating the discrete Riccati
#: equation); without them, the best proportional gains a small random search found (no velocity
#: means no damping: it falls within about a second and a half).
_GAINS_VELOCITY = (1.27, 1.08, 4.81, 4.89, -3.22, -1.15)
_GAINS_POSITION = (0.0, 0.24, -0.8)


def heuristic(obs: np.ndarray) -> np.ndarray:
    """A scripted player that reads only ``obs`` (either form): linear state feedback.

    With the velocities (6 entries) it balances the default start for the full 100,000 steps;
    with positions only (3 entries) it lasts 67 steps from the default start (random forces: about 11).
    """
    gains = _GAINS_VELOCITY if len(obs) == 6 else _GAINS_POSITION
    u = -sum(g * float(o) for g, o in zip(gains, obs))
    return np.array([-1.0 if u < -1.0 else (1.0 if u > 1.0 else u)], dtype=np.float32)
