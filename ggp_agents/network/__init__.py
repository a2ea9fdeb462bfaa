"""The one network type every algorithm compiles to, and its stacked form for whole generations.

A :class:`Network` is a feed-forward net stored as *layers* in topological order. Node values
live in one row ``v`` whose first ``n_inputs`` columns are the inputs; layer ``l`` computes
``size_l`` new columns from every column before it::

    v[:, start_l : start_l + size_l] = act_l(v[:, :start_l] @ W_l + b_l)

so a connection may skip layers, as NEAT's do. The last layer is the output layer (outputs are
sinks: nothing reads from them in the same step). Hidden layers use ``hidden_activation``, the
output layer ``output_activation``.

**Recurrent networks** add, per layer, weights ``R_l`` from the *previous step's* values of every
node (hidden and output, in column order: the network's *state*, ``n_nodes`` values, all 0.0 at
an episode's start)::

    v[:, start_l : start_l + size_l] = act_l(v[:, :start_l] @ W_l + state @ R_l + b_l)
    state = v[:, n_inputs:]        # after the whole step

So a recurrent edge (a self-loop, an edge closing a cycle, an edge out of an output) delays its
signal by one step, and every other edge is instantaneous. A network whose ``recurrent`` is empty
is feed-forward and has no state (``initial_state()`` is None).

:func:`stack` pads the networks of a generation into one :class:`NetworkBatch` whose forward
pass is a few array operations per column and layer, whatever the topologies.

**One summation order, so every forward pass gives the same bits.** A node's input is summed in
one fixed order on every path: its bias (plus ``0.0``, which turns a ``-0.0`` bias into ``+0.0``),
then ``value_j * weight_j`` for its columns ``j`` in increasing order, one rounded multiply and
one rounded add at a time (then, in a recurrent network, ``state_j * weight_j`` for its
recurrent sources in state order), never a BLAS dot product (whose blocking depends on the length and
the machine). A zero weight adds ``±0.0``, which leaves a sum that is not ``-0.0`` unchanged, and
the sum never is ``-0.0`` since it starts from ``+0.0`` or a non-zero bias; so skipping zero
weights (:meth:`Network.activate` walks only the connections) and adding the zero-padded columns
of a batch give the same floats, bit for bit, whenever the values are finite. Activations are
applied to numpy arrays on every path (``np.tanh`` on arrays is not ``math.tanh``). Where the
compiled kernels are on (:mod:`ggp_envs.compiled`), a batch's sums are a numba kernel that adds
in this same order, one rounding at a time, and ``np.tanh`` still runs on arrays (the sigmoids'
``* slope``, ``* 0.5`` and ``+ 0.5`` around it move into the kernels: the same operations).
Hence ``Network.activate``, ``Network.activate_batch`` and ``NetworkBatch.activate`` agree exactly, and
a batched evaluation reproduces a serial one (``ggp_agents.evaluation.batched``).
"""

from ggp_agents.network.activations import ACTIVATIONS, check_activation
from ggp_agents.network.batch import NetworkBatch, NetworkRows
from ggp_agents.network.single import Network
from ggp_agents.network.stacking import stack

__all__ = ["ACTIVATIONS", "Network", "NetworkBatch", "NetworkRows", "check_activation", "stack"]
