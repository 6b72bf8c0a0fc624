"""Peer planners side by side with ours: OMPL 2.x through :mod:`apapf.peers.ompl_adapter`
(same footprint validity check, same budget, same evaluator) and the ``apapf bench peers``
benchmark in :mod:`apapf.peers.bench` (task suites in :mod:`~apapf.peers.suites`, runs in
:mod:`~apapf.peers.runner`, summary and OMPL log in :mod:`~apapf.peers.report`).
Importing this package does not import OMPL."""
