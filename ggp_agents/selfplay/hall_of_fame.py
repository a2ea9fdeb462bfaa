"""The hall of fame: earlier champions a self-play generation is scored against, as plain JSON data."""

from __future__ import annotations

from ggp_agents.network import Network

__all__ = ["HallOfFame"]

_FORMAT = "ggp-hall-of-fame"
_VERSION = 1


class HallOfFame:
    """Earlier champions as networks, the most recent ``size`` kept, as plain JSON data."""

    def __init__(self, size: int = 10, every: int = 1):
        self.size, self.every = int(size), int(every)
        self.members: list[tuple[int, Network]] = []  # (generation it was best in, network)
        self.offered = 0  # generations offered so far (every ``every``-th is taken)

    def __len__(self) -> int:
        return len(self.members)

    def networks(self) -> list[Network]:
        return [n for _, n in self.members]

    def offer(self, generation: int, network: Network) -> bool:
        """Consider a generation's best; True if it joined (dropping the oldest beyond ``size``)."""
        taken = self.offered % self.every == 0
        self.offered += 1
        if taken:
            self.members.append((int(generation), network))
            del self.members[: -self.size]
        return taken

    def state_dict(self) -> dict:
        return {
            "format": _FORMAT,
            "format_version": _VERSION,
            "offered": self.offered,
            "members": [{"generation": g, "network": n.to_dict()} for g, n in self.members],
        }

    def load_state_dict(self, state: dict, n_inputs: int | None = None, n_outputs: int | None = None) -> None:
        """Take a :meth:`state_dict` back, validated: a ValueError names the first bad field (as
        ``hall_of_fame.members[2].network``) and what it must be. With ``n_inputs`` / ``n_outputs``,
        every member must be a network of those sizes (the run's game). Nothing changes on an error."""
        if not isinstance(state, dict) or state.get("format") != _FORMAT:
            raise ValueError(f"hall_of_fame: not a hall-of-fame state (expected format {_FORMAT!r})")
        if state.get("format_version") != _VERSION:
            raise ValueError(f"hall_of_fame: format_version {state.get('format_version')!r}; this ggp reads {_VERSION}")
        offered = state.get("offered")
        if not _is_count(offered):
            raise ValueError(f"hall_of_fame.offered must be a whole number >= 0, found {offered!r:.80}")
        members = state.get("members")
        if not isinstance(members, list):
            raise ValueError(f"hall_of_fame.members must be an array of {{generation, network}} objects, found {type(members).__name__}")
        if len(members) > offered:
            raise ValueError(f"hall_of_fame.members holds {len(members)} champions but only {offered} were offered")
        loaded = []
        for i, m in enumerate(members):
            where = f"hall_of_fame.members[{i}]"
            if not isinstance(m, dict) or set(m) != {"generation", "network"}:
                raise ValueError(f"{where} must be an object with the fields 'generation' and 'network', found {m!r:.80}")
            if not _is_count(m["generation"]):
                raise ValueError(f"{where}.generation must be a whole number >= 0, found {m['generation']!r:.80}")
            if not isinstance(m["network"], dict):
                raise ValueError(f"{where}.network must be a network object, found {type(m['network']).__name__}")
            try:
                network = Network.from_dict(m["network"])
            except ValueError as e:
                raise ValueError(f"{where}.network: {e}") from None
            for name, want in (("n_inputs", n_inputs), ("n_outputs", n_outputs)):
                if want is not None and getattr(network, name) != want:
                    raise ValueError(f"{where}.network has {name}={getattr(network, name)}; this run's game needs {want}")
            loaded.append((int(m["generation"]), network))
        self.offered = int(offered)
        self.members = loaded[-self.size :]


def _is_count(value) -> bool:
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0
