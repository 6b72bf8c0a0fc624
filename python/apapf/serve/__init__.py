"""``apapf serve``: a browser viewer of a running planner, with live replanning.

The page (``static/``: plain HTML, JavaScript and canvas, shipped in the package, no
build step, nothing fetched from elsewhere) shows the map, the obstacles, the prior
paths in the bank, the best plan and its metrics, the force field and the cost over
time. Dragging the start or the goal sets a new task; obstacles are added, dragged
and deleted as world updates, and the planner replans while it runs.

:class:`Session` (``session.py``) owns the running :class:`apapf.AnytimePlanner`;
``app.py`` is the web server (Starlette on uvicorn, the ``serve`` extra) with the
JSON API that the page and scripts use; ``command.py`` is the command line.
"""

from __future__ import annotations

from .session import RequestError, Session

__all__ = ["RequestError", "Session"]
