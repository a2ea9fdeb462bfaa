"""Historical markings: the global innovation counter and this generation's structural mutations.

Every new connection gene gets the next innovation number and every new hidden node the next
node id. Within one generation, the same structural mutation gets the same numbers wherever it
happens (section 3.2 of the paper): a new connection between the same two nodes reuses its
innovation number, and a split of the same connection reuses the new node's id and both new
innovation numbers. :meth:`InnovationTracker.new_generation` forgets this generation's table,
so the same mutation in a later generation gets new numbers.
"""

from __future__ import annotations

__all__ = ["InnovationTracker"]


class InnovationTracker:
    """Counters for innovation numbers and node ids, and this generation's table of mutations."""

    __slots__ = ("next_innovation", "next_node", "_connections", "_splits")

    def __init__(self, next_innovation: int, next_node: int):
        self.next_innovation = int(next_innovation)
        self.next_node = int(next_node)
        self._connections: dict[tuple[int, int], int] = {}
        self._splits: dict[int, tuple[int, int, int]] = {}

    def new_generation(self) -> None:
        """Forget this generation's mutations (the counters keep counting)."""
        self._connections.clear()
        self._splits.clear()

    def connection(self, in_node: int, out_node: int) -> int:
        """Innovation number of a new connection ``in_node -> out_node``."""
        key = (in_node, out_node)
        innovation = self._connections.get(key)
        if innovation is None:
            innovation = self._connections[key] = self.next_innovation
            self.next_innovation += 1
        return innovation

    def split(self, innovation: int, in_node: int, out_node: int) -> tuple[int, int, int]:
        """``(new node, innovation of in -> new, innovation of new -> out)`` for splitting ``innovation``."""
        numbers = self._splits.get(innovation)
        if numbers is None:
            node = self.next_node
            self.next_node += 1
            numbers = (node, self.connection(in_node, node), self.connection(node, out_node))
            self._splits[innovation] = numbers
        return numbers

    # --------------------------------------------------------------- plain data
    def state(self) -> dict:
        return {
            "next_innovation": self.next_innovation,
            "next_node": self.next_node,
            "connections": [[i, o, n] for (i, o), n in self._connections.items()],
            "splits": [[c, *numbers] for c, numbers in self._splits.items()],
        }

    @classmethod
    def from_state(cls, state: dict) -> "InnovationTracker":
        tracker = cls(state["next_innovation"], state["next_node"])
        tracker._connections = {(int(i), int(o)): int(n) for i, o, n in state.get("connections", ())}
        tracker._splits = {int(c): (int(a), int(b), int(d)) for c, a, b, d in state.get("splits", ())}
        return tracker
