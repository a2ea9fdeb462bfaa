"""SpaceAdapter: network sizes from spaces, observations in, actions out."""

import json

import numpy as np
import pytest
from gymnasium import spaces

from ggp_agents.spaces import SpaceAdapter, UnsupportedSpace, space_signature

ANY_ACTION = spaces.Discrete(2)
ANY_OBS = spaces.Box(-1.0, 1.0, (3,))


def adapter(obs=ANY_OBS, act=ANY_ACTION, activation="neat_sigmoid"):
    return SpaceAdapter(obs, act, activation)


# --------------------------------------------------------------- observations
@pytest.mark.parametrize("shape", [(1,), (5,), (3, 4), (2, 3, 4)])
def test_box_observation_of_any_shape_is_flattened(shape):
    space = spaces.Box(-5.0, 5.0, shape, dtype=np.float32)
    a = adapter(obs=space)
    assert a.n_inputs == int(np.prod(shape))
    obs = np.arange(np.prod(shape), dtype=np.float32).reshape(shape)
    x = a.encode(obs)
    assert x.shape == (a.n_inputs,) and x.dtype == np.float64
    assert np.array_equal(x, obs.ravel())


def test_discrete_observation_is_one_hot_with_start():
    a = adapter(obs=spaces.Discrete(4, start=-2))
    assert a.n_inputs == 4
    assert np.array_equal(a.encode(-2), [1, 0, 0, 0])
    assert np.array_equal(a.encode(1), [0, 0, 0, 1])


def test_dict_observation_is_flattened_like_gymnasium():
    space = spaces.Dict({"pos": spaces.Box(-1.0, 1.0, (2,)), "goal": spaces.Discrete(3), "flags": spaces.MultiBinary(2)})
    a = adapter(obs=space)
    assert a.n_inputs == 2 + 3 + 2
    obs = {"pos": np.array([0.25, -0.5], dtype=np.float32), "goal": 2, "flags": np.array([1, 0], dtype=np.int8)}
    x = a.encode(obs)
    assert np.array_equal(x, spaces.flatten(space, obs).astype(np.float64))
    # gymnasium orders Dict keys: flags, goal, pos
    assert np.array_equal(x, [1, 0, 0, 0, 1, 0.25, -0.5])


def test_tuple_observation_is_flattened_like_gymnasium():
    space = spaces.Tuple((spaces.Discrete(2), spaces.Box(0.0, 1.0, (2, 2)), spaces.MultiDiscrete([2, 3])))
    a = adapter(obs=space)
    assert a.n_inputs == 2 + 4 + 5
    obs = (1, np.array([[0.1, 0.2], [0.3, 0.4]], dtype=np.float32), np.array([1, 2]))
    x = a.encode(obs)
    assert x.shape == (11,)
    assert np.array_equal(x, spaces.flatten(space, obs).astype(np.float64))
    assert np.array_equal(x[:2], [0, 1]) and np.array_equal(x[-5:], [0, 1, 0, 0, 1])


# -------------------------------------------------------------------- actions
def test_discrete_action_is_argmax_plus_start():
    a = adapter(act=spaces.Discrete(3, start=5))
    assert a.n_outputs == 3
    assert a.decode(np.array([0.1, 0.9, 0.3])) == 6
    assert a.decode(np.array([0.7, 0.1, 0.3])) == 5
    assert a.action_space.contains(a.decode(np.array([0.0, 0.0, 1.0])))


@pytest.mark.parametrize(
    "activation, lo, hi", [("neat_sigmoid", 0.0, 1.0), ("sigmoid", 0.0, 1.0), ("tanh", -1.0, 1.0), ("clamped", -1.0, 1.0)]
)
def test_box_action_maps_the_output_range_onto_the_bounds(activation, lo, hi):
    space = spaces.Box(np.array([-2.0, 0.0, 10.0]), np.array([2.0, 1.0, 20.0]), dtype=np.float64)
    a = adapter(act=space, activation=activation)
    assert a.n_outputs == 3
    mid = (lo + hi) / 2
    assert np.array_equal(a.decode(np.full(3, lo)), space.low)
    assert np.array_equal(a.decode(np.full(3, hi)), space.high)
    assert np.allclose(a.decode(np.full(3, mid)), (space.low + space.high) / 2)
    assert np.allclose(a.decode(np.array([lo, mid, hi])), [-2.0, 0.5, 20.0])
    # outside the output range (cannot happen for sigmoid, can for a hand-made input): clipped
    assert np.array_equal(a.decode(np.full(3, hi + 5.0)), space.high)


def test_box_action_keeps_shape_and_dtype():
    space = spaces.Box(-1.0, 1.0, (2, 2), dtype=np.float32)
    a = adapter(act=space, activation="tanh")
    assert a.n_outputs == 4
    act = a.decode(np.array([-1.0, 0.0, 0.5, 1.0]))
    assert act.shape == (2, 2) and act.dtype == np.float32
    assert space.contains(act)
    assert np.array_equal(act, [[-1.0, 0.0], [0.5, 1.0]])


def test_box_action_from_an_unbounded_activation_is_clipped_to_the_bounds():
    space = spaces.Box(-2.0, 3.0, (3,), dtype=np.float64)
    a = adapter(act=space, activation="identity")
    assert np.array_equal(a.decode(np.array([-10.0, 1.5, 10.0])), [-2.0, 1.5, 3.0])


@pytest.mark.parametrize("activation, mid", [("neat_sigmoid", 0.5), ("tanh", 0.0), ("identity", 0.0)])
def test_multibinary_action_is_on_above_the_middle_of_the_output_range(activation, mid):
    space = spaces.MultiBinary(4)
    a = adapter(act=space, activation=activation)
    assert a.n_outputs == 4
    act = a.decode(np.array([mid - 0.1, mid + 0.1, mid, mid + 0.4]))
    assert np.array_equal(act, [0, 1, 0, 1])
    assert space.contains(act)


def test_multidiscrete_action_is_argmax_per_group_plus_start():
    space = spaces.MultiDiscrete([2, 3, 4], start=[0, 10, -1])
    a = adapter(act=space)
    assert a.n_outputs == 9
    out = np.array([0.1, 0.9, 0.5, 0.2, 0.8, 0.7, 0.1, 0.1, 0.1])
    act = a.decode(out)
    assert np.array_equal(act, [0 + 1, 10 + 2, -1 + 0])
    assert space.contains(act)
    assert np.array_equal(a.decode(np.array([1.0, 0, 0, 0, 1.0, 0, 0, 0, 1.0])), [0, 12, 2])


# ---------------------------------------------------------------- unsupported
@pytest.mark.parametrize(
    "obs, act, supported",
    [
        (spaces.Text(5), ANY_ACTION, "Box, Discrete"),
        (spaces.Graph(spaces.Box(0.0, 1.0, (2,)), None), ANY_ACTION, "Box, Discrete"),
        (spaces.Dict({"ok": ANY_OBS, "text": spaces.Text(3)}), ANY_ACTION, "Dict or Tuple"),
        (ANY_OBS, spaces.Text(5), "Discrete, Box with finite bounds"),
        (ANY_OBS, spaces.Box(-np.inf, np.inf, (2,)), "Discrete, Box with finite bounds"),
        (ANY_OBS, spaces.Box(np.array([0.0, 0.0]), np.array([1.0, np.inf]), dtype=np.float64), "Discrete, Box with finite bounds"),
        (ANY_OBS, spaces.Tuple((spaces.Discrete(2), spaces.Discrete(2))), "MultiBinary, MultiDiscrete"),
    ],
)
def test_unsupported_space_names_the_supported_ones(obs, act, supported):
    with pytest.raises(UnsupportedSpace, match="supported") as info:
        SpaceAdapter(obs, act)
    assert supported in str(info.value)
    assert isinstance(info.value, ValueError)


def test_unsupported_nested_observation_says_where():
    with pytest.raises(UnsupportedSpace, match=r"\['text'\]"):
        SpaceAdapter(spaces.Dict({"ok": ANY_OBS, "text": spaces.Text(3)}), ANY_ACTION)


# ------------------------------------------------------------------ signature
SIGNATURE_SPACES = [
    spaces.Box(-1.0, 2.0, (2, 3), dtype=np.float32),
    spaces.Discrete(4, start=1),
    spaces.MultiBinary(3),
    spaces.MultiDiscrete([2, 5], start=[1, 0]),
    spaces.Dict({"pos": spaces.Box(-1.0, 1.0, (2,)), "goal": spaces.Discrete(3)}),
    spaces.Tuple((spaces.Discrete(2), spaces.Box(0.0, 1.0, (1,)))),
]


@pytest.mark.parametrize("space", SIGNATURE_SPACES, ids=lambda s: type(s).__name__)
def test_space_signature_round_trips_through_json(space):
    sig = space_signature(space)
    assert json.loads(json.dumps(sig)) == sig
    assert space_signature(space) == sig  # a function of the space alone


def test_space_signature_differs_when_spaces_differ():
    variants = [
        spaces.Box(-1.0, 1.0, (3,)),
        spaces.Box(-1.0, 1.0, (4,)),
        spaces.Box(-1.0, 2.0, (3,)),
        spaces.Box(-1.0, 1.0, (3, 1)),
        spaces.Discrete(3),
        spaces.Discrete(4),
        spaces.Discrete(3, start=1),
        spaces.MultiBinary(3),
        spaces.MultiDiscrete([3]),
        spaces.MultiDiscrete([3], start=[1]),
        spaces.Dict({"a": spaces.Discrete(3)}),
        spaces.Dict({"b": spaces.Discrete(3)}),
        spaces.Tuple((spaces.Discrete(3),)),
    ]
    sigs = [json.dumps(space_signature(s), sort_keys=True) for s in variants]
    assert len(set(sigs)) == len(variants)


def test_adapter_signature_holds_both_spaces():
    obs, act = spaces.Box(-1.0, 1.0, (3,)), spaces.Discrete(2)
    a = SpaceAdapter(obs, act)
    assert a.signature() == {"observation": space_signature(obs), "action": space_signature(act)}
    assert SpaceAdapter(obs, spaces.Discrete(3)).signature() != a.signature()
