"""Networks packed for workers (ggp_agents.network.wire) and stacked from the packed form."""

import pickle

import numpy as np
import pytest

from ggp_agents.cne import CNE, CNEConfig
from ggp_agents.neat import NEAT, NEATConfig
from ggp_agents.network import Network, NetworkBatch, stack
from ggp_agents.network.wire import Packed, pack, unpack


def neat_population(network="feedforward", generations=6, pop_size=40, seed=3):
    """A NEAT generation with many shapes: hidden layers of several depths, and recurrent edges if asked."""
    config = NEATConfig(pop_size=pop_size, network=network, add_connection_rate=0.7, add_node_rate=0.4)
    neat = NEAT(config, 5, 3, seed=seed)
    rng = np.random.default_rng(seed)
    for _ in range(generations):
        neat.ask()
        neat.tell(rng.random(pop_size).tolist())
    return [neat.network(g) for g in neat.ask()]


def arrays(net: Network) -> list:
    return list(net.weights + net.biases + net.recurrent)


def assert_same_batch(a: NetworkBatch, b: NetworkBatch) -> None:
    assert a.sizes == b.sizes and a.P == b.P
    assert (a.recurrent is None) == (b.recurrent is None)
    for x, y in zip(a.weights + a.biases + (a.recurrent or []), b.weights + b.biases + (b.recurrent or []), strict=True):
        assert x.shape == y.shape and x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)
    if a.node_index is None:
        assert b.node_index is None
    else:
        for x, y in zip(a.node_index, b.node_index, strict=True):
            np.testing.assert_array_equal(x, y)


@pytest.mark.parametrize("network", ["feedforward", "recurrent"])
def test_a_packed_chunk_unpacks_to_the_same_networks_through_pickle(network):
    nets = neat_population(network)
    assert len({tuple(w.shape for w in n.weights) for n in nets}) > 3  # several shapes, not one
    assert any(n.recurrent for n in nets) == (network == "recurrent")
    chunk = pack(nets)
    assert isinstance(chunk, Packed) and len(chunk) == len(nets)
    back = unpack(pickle.loads(pickle.dumps(chunk)))
    for net, other in zip(nets, back, strict=True):
        assert (other.n_inputs, other.n_outputs, other.hidden_activation, other.output_activation) == (
            net.n_inputs, net.n_outputs, net.hidden_activation, net.output_activation)
        assert len(arrays(other)) == len(arrays(net))
        for x, y in zip(arrays(net), arrays(other)):
            assert x.shape == y.shape
            np.testing.assert_array_equal(x, y)
        assert other.node_keys == ()  # labels for drawings stay behind
        x = np.linspace(-1, 1, net.n_inputs)
        np.testing.assert_array_equal(other.activate(x, other.initial_state()), net.activate(x, net.initial_state()))


@pytest.mark.parametrize("network", ["feedforward", "recurrent"])
def test_stacking_a_generation_gives_the_arrays_of_one_placement_per_shape(network):
    nets = neat_population(network, seed=11)
    assert_same_batch(stack(nets), NetworkBatch(nets))
    assert_same_batch(stack(pack(nets)), NetworkBatch(nets))


def test_cne_networks_with_elman_layers_stack_the_same_way():
    cne = CNE(CNEConfig(pop_size=6, hidden_sizes=(3, 2), recurrent=True), 4, 2, seed=0)
    nets = [cne.network(c) for c in cne.ask()]
    assert all(n.recurrent for n in nets)
    assert_same_batch(stack(nets), NetworkBatch(nets))


def test_networks_that_cannot_pack_travel_as_a_list():
    rng = np.random.default_rng(0)
    a = Network(2, 1, (rng.normal(size=(2, 1)),), (rng.normal(size=1),), "tanh", "tanh")
    other_activation = Network(2, 1, (rng.normal(size=(2, 1)),), (rng.normal(size=1),), "relu", "tanh")
    float32 = Network(2, 1, (rng.normal(size=(2, 1)).astype(np.float32),), (rng.normal(size=1).astype(np.float32),), "tanh", "tanh")
    for nets in ([a, other_activation], [a, float32]):
        chunk = pack(nets)
        assert isinstance(chunk, list) and chunk == nets
        assert unpack(chunk) == nets
    assert pack([]) == []
    with pytest.raises(ValueError, match="share n_inputs, n_outputs and activations"):
        stack([a, other_activation])


def test_arrays_that_are_not_contiguous_pack_by_value():
    rng = np.random.default_rng(4)
    w = rng.normal(size=(3, 4)).T  # a transposed view: Fortran order
    net = Network(4, 3, (w,), (rng.normal(size=3),), "tanh", "tanh")
    (back,) = unpack(pack([net]))
    np.testing.assert_array_equal(back.weights[0], w)


def test_a_chunk_whose_values_do_not_fit_its_layout_is_refused():
    nets = neat_population(generations=2)
    chunk = pack(nets)
    short = Packed(chunk.count, chunk.n_inputs, chunk.n_outputs, chunk.hidden_activation, chunk.output_activation,
                   chunk.layers, chunk.recurrent, chunk.sizes, chunk.values[:-1])
    with pytest.raises(ValueError, match="does not fit its layout"):
        unpack(short)
    with pytest.raises(ValueError, match="do not account for"):
        stack(short)
