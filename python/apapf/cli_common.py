"""What the command line's commands share: exit codes, the usage error, the output
folder, and stopping on SIGINT / SIGTERM.

Signals: :class:`Interruption` replaces the SIGINT and SIGTERM handlers for the
duration of a command. Each handler sets a :class:`apapf.StopToken`, which the core
polls, and remembers the signal. A command that can finish gracefully (plan, sim)
calls :meth:`Interruption.graceful`: the first signal then only sets the token, the
core returns its best result so far within milliseconds, and the command writes
it with status ``interrupted`` and exits 130 (SIGINT) or 143 (SIGTERM). Otherwise,
and on a second signal, the handler raises :class:`SignalInterrupt` at once (the
binding runs Python's signal handlers while the core works without the GIL).
"""

from __future__ import annotations

import argparse
import signal
from pathlib import Path
from types import FrameType, TracebackType

from ._core import StopToken
from .inputs import build_scenario
from .scenario import Scenario

__all__ = [
    "EXIT_BAD_INPUT",
    "EXIT_OK",
    "EXIT_PLANNING_FAILED",
    "INPUT_OPTIONS",
    "STOP_SIGNALS",
    "Interruption",
    "SignalInterrupt",
    "UsageError",
    "interruption_of",
    "nonneg_int",
    "out_dir",
    "positive_int",
    "scenario_from_args",
    "signal_exit_code",
]

EXIT_OK = 0
EXIT_BAD_INPUT = 1
EXIT_PLANNING_FAILED = 2
#: The signals that stop a command.
STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


class UsageError(Exception):
    """A bad command line (reported like any other bad input)."""


def signal_exit_code(signum: int) -> int:
    """The shell's exit code for death by ``signum``: 128 + the signal number
    (130 for SIGINT, 143 for SIGTERM)."""
    return 128 + int(signum)


class SignalInterrupt(KeyboardInterrupt):
    """SIGINT or SIGTERM arrived while a command could not stop gracefully."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = int(signum)

    @property
    def exit_code(self) -> int:
        return signal_exit_code(self.signum)


class Interruption:
    """SIGINT / SIGTERM handling for one command (a context manager; see the module doc).

    Attributes:
        token: the :class:`apapf.StopToken` every signal sets; pass it to
            :func:`apapf.plan` and :func:`apapf.sim.simulate`.
        signum: the first signal received, or None.
    """

    def __init__(self) -> None:
        self.token = StopToken()
        self.signum: int | None = None
        self._graceful = False
        self._previous: dict[int, object] = {}

    def graceful(self) -> StopToken:
        """Lets the first signal only set the token (the command then finishes with
        the best result so far); returns the token."""
        self._graceful = True
        return self.token

    def immediate(self) -> None:
        """From now on a signal raises at once (for slow work after the results are
        written, e.g. figures); raises at once if one came already."""
        self._graceful = False
        if self.signum is not None:
            raise SignalInterrupt(self.signum)

    @property
    def exit_code(self) -> int | None:
        """130 / 143 after SIGINT / SIGTERM, None without a signal."""
        return None if self.signum is None else signal_exit_code(self.signum)

    def _handle(self, signum: int, frame: FrameType | None) -> None:
        first = self.signum is None
        if first:
            self.signum = signum
        self.token.stop()
        if not (self._graceful and first):
            raise SignalInterrupt(self.signum if self.signum is not None else signum)

    def __enter__(self) -> Interruption:
        for sig in STOP_SIGNALS:
            self._previous[sig] = signal.signal(sig, self._handle)
        return self

    def __exit__(
        self, exc_type: type[BaseException] | None, exc: BaseException | None, tb: TracebackType | None
    ) -> None:
        for sig, previous in self._previous.items():
            signal.signal(sig, previous)  # type: ignore[arg-type]
        self._previous.clear()


def nonneg_int(text: str) -> int:
    """An argparse type: an integer >= 0."""
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}") from None
    if v < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative integer, got {text!r}")
    return v


def positive_int(text: str) -> int:
    """An argparse type: an integer >= 1."""
    v = nonneg_int(text)
    if v < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}")
    return v


def out_dir(path: str) -> Path:
    """The output folder ``--out path``, created if missing; ``OSError`` naming
    ``--out`` when it cannot be."""
    out = Path(path)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise OSError(f"--out {path}: cannot create the folder: {e.strerror or e}") from None
    if not out.is_dir():
        raise OSError(f"--out {path}: not a folder")
    return out


def interruption_of(args: argparse.Namespace) -> Interruption:
    """The command's :class:`Interruption` (``main`` puts one on ``args``; a command
    called directly without ``main`` gets a fresh one that installs no handler)."""
    found = getattr(args, "interruption", None)
    return found if isinstance(found, Interruption) else Interruption()


#: The options every command reading a scenario has (argparse destinations, the
#: keyword arguments of :func:`apapf.inputs.build_scenario`).
INPUT_OPTIONS = (
    "vehicle",
    "start",
    "goal",
    "goal_tolerance",
    "heading_tolerance",
    "resolution",
    "scen",
    "task",
    "unknown",
)


def scenario_from_args(args: argparse.Namespace, spec: str | None = None) -> Scenario:
    """The scenario named by ``spec`` (default: the SCENARIO argument) with the
    command's :data:`INPUT_OPTIONS` (see :func:`apapf.inputs.build_scenario`)."""
    options = {k: getattr(args, k, None) for k in INPUT_OPTIONS}
    return build_scenario(args.scenario if spec is None else spec, **options)
