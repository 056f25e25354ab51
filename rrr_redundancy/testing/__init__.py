"""
The harness around the node suite: start node processes, monitor and drive a run.

Not part of the control software: no node imports it. The main job ``rrr-mock-run``
(:mod:`.run_mock`), the tests and the benchmarks use it to start the nodes as their own
processes and clean up after them (:mod:`.processes`) and to record and drive a run over the
real middleware (:mod:`.monitor`). It lives in the installed package, not under ``test/``,
because ``rrr-mock-run`` is an installed console script, the newcomer's first command.
"""
