"""Reports of what an agent learned: videos, network drawings, training plots.

- :func:`record` (``ggp record``): a champion playing, headless, as an MP4 or a GIF;
  :func:`record_match`: a two-player champion against the computer or a champion;
- :func:`network_graph` and :func:`draw_network`: a champion's network as graph data, then as a
  picture (Graphviz ``dot`` when installed, matplotlib otherwise);
- :func:`write_report` (``ggp report``): ``report.html`` and ``report.md`` for a run directory;
- :func:`write_comparison` (``ggp report A B ...``): one report comparing several runs;
- :func:`list_runs` (``ggp runs``): the runs under a folder, each one's facts (:class:`RunFacts`).

Videos, plots and drawings need the ``report`` extra (``pip install 'ggp[report]'``); the
modules import those packages only when they draw.
"""

from ggp_agents.reports.compare import write_comparison
from ggp_agents.reports.drawing import Edge, Graph, Node, draw_network, network_graph
from ggp_agents.reports.listing import RunFacts, list_runs
from ggp_agents.reports.record import main_record, record, record_match
from ggp_agents.reports.report import main_report, write_report

__all__ = [
    "Edge", "Graph", "Node", "RunFacts", "draw_network", "list_runs", "main_record", "main_report", "network_graph", "record", "record_match",
    "write_comparison", "write_report",
]
