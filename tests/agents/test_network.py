import json
import pickle

import numpy as np
import pytest

from ggp_agents.network import ACTIVATIONS, Network, stack


def random_network(rng, n_in, n_out, hidden_sizes, density=0.6, act="neat_sigmoid"):
    weights, biases, width = [], [], n_in
    for size in list(hidden_sizes) + [n_out]:
        w = rng.normal(size=(width, size)) * (rng.random((width, size)) < density)
        weights.append(w)
        biases.append(rng.normal(size=size))
        width += size
    return Network(n_in, n_out, tuple(weights), tuple(biases), act, act)


def test_single_layer_matches_hand_computation():
    w = np.array([[1.0], [-2.0]])
    net = Network(2, 1, (w,), (np.array([0.5]),), "identity", "identity")
    assert net.activate([3.0, 1.0])[0] == pytest.approx(3.0 - 2.0 + 0.5)


def test_skip_connections_read_inputs_and_earlier_layers():
    # hidden h = relu(x0 - x1); output = x0 + 2 h
    w0 = np.array([[1.0], [-1.0]])
    w1 = np.array([[1.0], [0.0], [2.0]])
    net = Network(2, 1, (w0, w1), (np.zeros(1), np.zeros(1)), "relu", "identity")
    assert net.activate([3.0, 1.0])[0] == pytest.approx(3.0 + 4.0)
    assert net.activate([1.0, 3.0])[0] == pytest.approx(1.0)


def test_batched_forward_pass_equals_one_at_a_time():
    rng = np.random.default_rng(0)
    net = random_network(rng, 5, 3, [4, 2])
    X = rng.normal(size=(32, 5))
    np.testing.assert_allclose(net.activate_batch(X), np.stack([net.activate(x) for x in X]), rtol=0, atol=1e-12)


def test_stacked_generation_equals_each_network_alone():
    rng = np.random.default_rng(1)
    nets = [random_network(rng, 4, 2, hs) for hs in ([], [3], [2, 5], [1, 1, 1], [6])]
    batch = stack(nets)
    X = rng.normal(size=(len(nets), 7, 4))
    out = batch.activate(X)
    for p, net in enumerate(nets):
        np.testing.assert_allclose(out[p], net.activate_batch(X[p]), rtol=0, atol=1e-12)


def test_json_round_trip_is_exact():
    rng = np.random.default_rng(2)
    net = random_network(rng, 3, 2, [4, 0, 2], act="tanh")
    back = Network.from_dict(json.loads(json.dumps(net.to_dict())))
    X = rng.normal(size=(10, 3))
    np.testing.assert_array_equal(back.activate_batch(X), net.activate_batch(X))


@pytest.mark.parametrize("kind", ["feed-forward", "recurrent", "float32"])
def test_a_pickled_network_is_the_same_network_and_leaves_its_cached_plans_behind(kind):
    rng = np.random.default_rng(3)
    net = random_network(rng, 3, 2, [4, 0, 2], act="tanh")
    if kind == "recurrent":
        recurrent = tuple(rng.normal(size=(net.n_nodes, w.shape[1])) for w in net.weights)
        net = Network(3, 2, net.weights, net.biases, "tanh", "relu", node_keys=tuple(range(net.n_nodes)), recurrent=recurrent)
    elif kind == "float32":
        net = Network(3, 2, tuple(w.astype(np.float32) for w in net.weights), tuple(b.astype(np.float32) for b in net.biases), "tanh", "tanh")
    text = pickle.dumps(net)
    assert net.plan  # built and cached now: not pickled
    assert pickle.dumps(net) == text
    back = pickle.loads(text)
    assert "plan" not in back.__dict__
    for name in ("n_inputs", "n_outputs", "hidden_activation", "output_activation", "node_keys"):
        assert getattr(back, name) == getattr(net, name)
    for field in ("weights", "biases", "recurrent"):
        assert len(getattr(back, field)) == len(getattr(net, field))
        for a, b in zip(getattr(back, field), getattr(net, field)):
            assert a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    X = rng.normal(size=(6, 3))
    state, back_state = net.initial_state(), back.initial_state()
    for x in X:
        np.testing.assert_array_equal(back.activate(x, back_state), net.activate(x, state))
    assert back.plan == net.plan


@pytest.mark.parametrize("name", sorted(ACTIVATIONS))
def test_activations_are_finite_on_huge_inputs(name):
    x = np.array([-1e6, -1.0, 0.0, 1.0, 1e6])
    assert np.all(np.isfinite(ACTIVATIONS[name](x)))


def test_wrong_input_width_is_a_clear_error():
    net = random_network(np.random.default_rng(0), 3, 1, [])
    with pytest.raises(ValueError, match="expects 3 inputs"):
        net.activate([1.0, 2.0])
    with pytest.raises(ValueError, match="expects 3 inputs"):
        net.activate_batch(np.zeros((4, 5)))


def test_unknown_activation_lists_the_choices():
    with pytest.raises(ValueError, match="hidden_activation.*tanh"):
        Network(1, 1, (np.zeros((1, 1)),), (np.zeros(1),), "swish", "tanh")


def test_layer_shapes_are_checked():
    with pytest.raises(ValueError, match="layer 0"):
        Network(2, 1, (np.zeros((3, 1)),), (np.zeros(1),))
