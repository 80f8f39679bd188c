"""What a running study tells its user: one progress display and plain log lines.

Everything goes through the standard :mod:`logging` logger ``"pegvib_opt"`` (and its
children, e.g. ``"pegvib_opt.kernels"``): library code only logs, and only the
command line (or a user who wants the lines, ``pegvib_opt.configure_logging()``)
installs a handler, :func:`configure_logging`.

A study run is a sequence of *sections* (stages). The workflow marks where each
begins with :func:`stage` (one line per section, no re-indented blocks); the section
ends where the next begins or where the study ends. Then

* when stderr is a terminal (and progress is not hidden), there is **one** progress
  bar per study, ``study-impact 2/5 claims: 37%|███ | 3/8 [00:05<00:09]``: the stage
  and how many there are, the counts of the current section (its own total, or that
  of the work running inside it: grid chunks, Optuna trials) and their ETA; the work
  inside a section never draws a bar of its own (:func:`task`);
* every finished section is one log line at INFO with its wall time
  (``2026-12-18T15:00:29Z INFO study-impact: section 2/5 'claims' done in 3.2 s``),
  written above the bar in a terminal and as plain timestamped lines when stderr is
  a file or a pipe;
* ``--quiet`` shows warnings and errors only (no bar), ``--verbose`` adds DEBUG lines
  (each section's start, each piece of work inside it with its time).

Outside a study (a library call in a notebook) :func:`task` is an ordinary tqdm bar,
shown only when asked for, as before.
"""

from __future__ import annotations

import contextlib
import logging
import sys
import time
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

__all__ = ["LOGGER_NAME", "get_logger", "configure_logging", "study_progress", "stage",
           "staged", "plan", "advance", "task", "track",
           "active_study"]

LOGGER_NAME = "pegvib_opt"
_HANDLER_NAME = "pegvib_opt-stderr"


def get_logger(child: str | None = None) -> logging.Logger:
    """The package's logger ``"pegvib_opt"`` (or its child ``"pegvib_opt.<child>"``)."""
    return logging.getLogger(LOGGER_NAME if not child else f"{LOGGER_NAME}.{child}")


log = get_logger()


class _TqdmAwareHandler(logging.StreamHandler):
    """Writes each record on its own line without breaking a live progress bar
    (``tqdm.write`` clears the bar, prints, redraws it)."""

    def __init__(self, stream: Any = None) -> None:
        super().__init__(stream)
        self._follow = stream is None  # stderr as it is when each line is written

    def emit(self, record: logging.LogRecord) -> None:
        try:
            msg = self.format(record)
            stream = sys.stderr if self._follow else self.stream
            if _ACTIVE is not None and _ACTIVE.bar is not None:
                from tqdm.auto import tqdm

                tqdm.write(msg, file=stream)
            else:
                stream.write(msg + "\n")
            stream.flush()
        except Exception:  # pragma: no cover - logging must never raise
            self.handleError(record)


def configure_logging(quiet: bool = False, verbose: bool = False, *, stream: Any = None
                      ) -> logging.Logger:
    """Send the ``"pegvib_opt"`` log to ``stream`` (default: stderr) as plain lines
    ``<UTC time> <LEVEL> <message>``: INFO and above by default, WARNING and above
    with ``quiet``, DEBUG and above with ``verbose`` (both: a ParameterError).
    Calling it again replaces the handler it installed (never another one). The
    records still reach the root logger's handlers too (none unless the program set
    some: then it sees them twice, or skip this call). Returns the logger."""
    if quiet and verbose:
        from ..errors import ParameterError

        raise ParameterError("quiet and verbose cannot both be set")
    logger = get_logger()
    for h in list(logger.handlers):
        if h.get_name() == _HANDLER_NAME:
            logger.removeHandler(h)
    handler = _TqdmAwareHandler(stream)
    handler.set_name(_HANDLER_NAME)
    fmt = logging.Formatter("%(asctime)s %(levelname)s %(message)s",
                            datefmt="%Y-%m-%dT%H:%M:%SZ")
    fmt.converter = time.gmtime
    handler.setFormatter(fmt)
    logger.addHandler(handler)
    logger.setLevel(logging.WARNING if quiet else logging.DEBUG if verbose else logging.INFO)
    return logger


def _stderr_is_terminal() -> bool:
    try:
        return sys.stderr.isatty()
    except (AttributeError, ValueError):
        return False


# ---------------------------------------------------------------------------- the study
class _Study:
    """The progress of one study run (private; see :func:`study_progress`)."""

    def __init__(self, name: str, show: bool) -> None:
        self.name, self.show = name, show
        self.bar: Any = None
        self.planned: list[str] | None = None
        self.index = 0
        self.section: str | None = None
        self.section_total: int | None = None
        self.section_done = 0
        self.section_t0 = 0.0
        self.t0 = time.perf_counter()
        self.tasks: list[_Task] = []

    # -- display
    def _label(self) -> str:
        n = f"/{len(self.planned)}" if self.planned and self.index <= len(self.planned) else ""
        return f"{self.name} {self.index}{n} {self.section}" if self.section else self.name

    def _ensure_bar(self) -> None:
        if self.show and self.bar is None:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=None, desc=self._label(), leave=False, file=sys.stderr,
                            dynamic_ncols=True)

    def _redraw(self, *, reset: bool = False) -> None:
        if not self.show:
            return
        self._ensure_bar()
        bar = self.bar
        inner = self.tasks[-1] if self.tasks else None
        if self.section_total is not None or inner is None:
            total, done = self.section_total, self.section_done
        else:
            total, done = inner.total, inner.done
        if reset:
            bar.reset(total=total)
        elif bar.total != total:
            bar.total = total
        bar.set_description_str(self._label(), refresh=False)
        bar.set_postfix_str(inner.desc if inner is not None and inner.desc else "",
                            refresh=False)
        bar.n = done if total is None else min(done, total)
        bar.refresh()

    # -- sections
    def begin(self, name: str, total: int | None) -> None:
        self.end()
        self.index += 1
        self.section, self.section_total, self.section_done = name, total, 0
        self.section_t0 = time.perf_counter()
        log.debug("%s: section %s '%s' started", self.name, self._pos(), name)
        self._redraw(reset=True)

    def _pos(self) -> str:
        return f"{self.index}/{len(self.planned)}" if self.planned else f"{self.index}"

    def end(self, how: str = "done") -> None:
        if self.section is None:
            return
        dt = time.perf_counter() - self.section_t0
        count = f", {self.section_done} of {self.section_total}" \
            if self.section_total is not None else ""
        log.info("%s: section %s '%s' %s in %.1f s%s", self.name, self._pos(), self.section,
                 how, dt, count)
        self.section = None

    def close(self, how: str = "finished") -> None:
        if self.bar is not None:  # the bar goes first: the last lines stay plain
            self.bar.close()
            self.bar = None
        self.end("done" if how == "finished" else how)
        log.info("%s: %s in %.1f s (%d section%s)", self.name, how,
                 time.perf_counter() - self.t0, self.index, "" if self.index == 1 else "s")


_ACTIVE: _Study | None = None


def active_study() -> str | None:
    """The name of the study whose progress is being shown, or ``None``."""
    return _ACTIVE.name if _ACTIVE is not None else None


@contextlib.contextmanager
def study_progress(name: str, *, show: bool | None = None) -> Iterator[None]:
    """Track the study ``name`` for the duration of the block: its sections
    (:func:`stage`) in one display, one INFO line per finished section and one for the
    study. ``show``: draw the bar, when stderr is a terminal and the ``pegvib_opt``
    logger is not set quieter than INFO (``--quiet``). Inside another study's block it
    does nothing (the inner work is part of the outer study)."""
    global _ACTIVE
    if _ACTIVE is not None:
        yield
        return
    if show is None:
        show = True
    show = bool(show) and _stderr_is_terminal() and log.level <= logging.INFO
    study = _ACTIVE = _Study(name, show)
    log.info("%s: started", name)
    how = "failed"
    try:
        yield
        how = "finished"
    except KeyboardInterrupt:
        how = "interrupted"
        raise
    finally:
        _ACTIVE = None
        study.close(how)


def plan(stages: Sequence[str]) -> None:
    """Declare the sections this study will run (their names, in order), so the
    display and the log say ``2/5``. Optional; a no-op outside a study."""
    if _ACTIVE is not None:
        _ACTIVE.planned = [str(s) for s in stages]


def stage(name: str, *, total: int | None = None) -> None:
    """Begin the next section ``name`` of the running study (the previous one ends
    here, with its log line). ``total``: how many items it counts (:func:`advance`);
    without it the display counts the work running inside it. Outside a study only a
    DEBUG line is logged."""
    if _ACTIVE is None:
        log.debug("section '%s'", name)
        return
    _ACTIVE.begin(str(name), None if total is None else int(total))


def staged(name: str, fn: Any, /, *args: Any, **kwargs: Any) -> Any:
    """``fn(*args, **kwargs)`` as the next section ``name`` (:func:`stage`, then the call)."""
    stage(name)
    return fn(*args, **kwargs)


def advance(n: int = 1) -> None:
    """Count ``n`` more items done in the current section (see :func:`stage`)."""
    if _ACTIVE is not None and _ACTIVE.section is not None:
        _ACTIVE.section_done += int(n)
        _ACTIVE._redraw()


# ---------------------------------------------------------------------------- work inside
class _Task:
    """A piece of work inside a section: its counts feed the study's one display."""

    def __init__(self, study: _Study, total: int | None, desc: str, initial: int) -> None:
        self.study, self.total, self.desc, self.done = study, total, desc, initial
        self.t0 = time.perf_counter()
        study.tasks.append(self)
        study._redraw(reset=study.section_total is None)

    def update(self, n: int = 1) -> None:
        self.done += n
        self.study._redraw()

    def set_done(self, n: int) -> None:
        """Set the count (for work counted by polling, e.g. Optuna trials)."""
        if n != self.done:
            self.done = n
            self.study._redraw()

    def close(self) -> None:
        if self in self.study.tasks:
            self.study.tasks.remove(self)
            log.debug("%s: %s: %s in %.1f s", self.study.name, self.study.section or "-",
                      self.desc, time.perf_counter() - self.t0)
            if self.study.tasks:  # else the bar keeps this task's last counts
                self.study._redraw()

    def __enter__(self) -> _Task:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


class _Bar:
    """The same interface over a plain tqdm bar (work run outside any study)."""

    def __init__(self, total: int | None, desc: str, show: bool, initial: int) -> None:
        from tqdm.auto import tqdm

        self._bar = tqdm(total=total, initial=initial, desc=desc, disable=not show,
                         leave=False)

    def update(self, n: int = 1) -> None:
        self._bar.update(n)

    def set_done(self, n: int) -> None:
        self._bar.n = n
        self._bar.refresh()

    def close(self) -> None:
        self._bar.close()

    def __enter__(self) -> _Bar:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def task(total: int | None, desc: str, *, show: bool = False, initial: int = 0
         ) -> _Task | _Bar:
    """A counter for work of ``total`` items named ``desc`` (``update(n)``,
    ``set_done(n)``, ``close()``, or use it as a context manager). Inside a study it
    feeds the study's one display (``show`` is then the study's business); outside
    one it is a tqdm bar, drawn when ``show``."""
    if _ACTIVE is not None:
        return _Task(_ACTIVE, total, desc, initial)
    return _Bar(total, desc, show, initial)


def track(items: Iterable[Any], desc: str, *, show: bool = False) -> Iterator[Any]:
    """``items`` one by one, each counted by a :func:`task` (a drop-in for
    ``tqdm(items, desc=desc, disable=not show)`` that joins the study's display)."""
    items = list(items)
    with task(len(items), desc, show=show) as t:
        for it in items:
            yield it
            t.update(1)
