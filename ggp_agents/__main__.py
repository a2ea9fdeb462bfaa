"""``python -m ggp_agents``: the ``ggp`` command line (see :mod:`ggp_agents.cli`)."""

from ggp_agents.cli import main

raise SystemExit(main())
