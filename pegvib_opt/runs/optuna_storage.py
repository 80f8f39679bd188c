"""Optuna storages for the searches (used by :mod:`.optuna_search`): a journal file
(one machine, several processes) or an RDB URL (several machines), both with
heartbeats so a dead worker's trial is found stale and retried.

``HEARTBEAT_INTERVAL_S`` and ``GRACE_PERIOD_S`` are read when a storage is made, so
a test may lower them on this module.
"""

from __future__ import annotations

import os
import re
import threading
import time
import warnings
from typing import Any

from ..errors import ParameterError

__all__ = ["make_storage", "check_storage", "normalise_url", "redact", "recover_interrupted", "HEARTBEAT_INTERVAL_S", "GRACE_PERIOD_S",
           "MAX_RETRY", "shared_storage"]

#: seconds between heartbeats of a running trial (an integer, as Optuna's RDB wants)
HEARTBEAT_INTERVAL_S = 2
#: a running trial without a heartbeat for this long is stale: failed and retried
GRACE_PERIOD_S = 10
MAX_RETRY = 3
_HB_ATTR = "pegvib_opt:heartbeat"
_JOURNALS: dict[tuple[str, int, int], Any] = {}


# ------------------------------------------------------------------------ URLs, secrets
_PASSWORD = re.compile(r"(?P<head>\b[A-Za-z][A-Za-z0-9+.-]*://[^:/@\s'\"]*:)(?P<pw>[^@\s'\"]*)@")


def redact(text: Any) -> Any:
    """``text`` with the password of every URL in it replaced by ``***``
    (``postgresql://user:***@host/db``); other values are returned as they are. Used
    on every file a run writes that can hold a storage URL, and on every message."""
    if not isinstance(text, str):
        return text
    return _PASSWORD.sub(lambda m: f"{m['head']}***@", text)


def redact_tree(obj: Any) -> Any:
    """:func:`redact` through dicts, lists and tuples."""
    if isinstance(obj, str):
        return redact(obj)
    if isinstance(obj, dict):
        return {k: redact_tree(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(redact_tree(v) for v in obj)
    return obj


#: SQLAlchemy dialect -> the DBAPI drivers pegvib_opt knows, in order of preference
_DRIVERS = {"postgresql": (("psycopg2", "psycopg2"), ("psycopg", "psycopg")),
            "postgres": (("psycopg2", "psycopg2"), ("psycopg", "psycopg")),
            "mysql": (("pymysql", "pymysql"), ("MySQLdb", "mysqldb"))}


def normalise_url(url: str) -> str:
    """An RDB URL with its driver made explicit: ``postgresql://user@host/db`` (the form in
    the README) becomes ``postgresql+psycopg2://...`` when psycopg2 (the ``distributed``
    extra) is installed, else ``postgresql+psycopg://...`` (psycopg 3); SQLAlchemy alone
    would pick psycopg 3 and fail when only psycopg2 is there. A URL that already names
    its driver (``postgresql+psycopg2://``), SQLite and others are returned as they are."""
    import importlib.util

    scheme, sep, rest = url.partition("://")
    if not sep or "+" in scheme or scheme.lower() not in _DRIVERS:
        return url
    for module, driver in _DRIVERS[scheme.lower()]:
        if importlib.util.find_spec(module) is not None:
            dialect = "postgresql" if scheme.lower() == "postgres" else scheme.lower()
            return f"{dialect}+{driver}://{rest}"
    names = " or ".join(m for m, _ in _DRIVERS[scheme.lower()])
    raise ParameterError(f"storage {redact(url)!r} needs a database driver ({names}): "
                         f"pip install 'pegvib_opt[distributed]'")


# ----------------------------------------------------------------------------- storage
class _FlockLock:
    """Journal-file lock on ``fcntl.flock``: the kernel releases it when its process
    dies, so a SIGKILLed worker never blocks the others (Optuna's symlink lock waits
    out a 30 s grace period instead)."""

    def __init__(self, path: str) -> None:
        self._path = path
        self._local = threading.local()

    def acquire(self) -> bool:
        import fcntl

        fd = os.open(self._path, os.O_CREAT | os.O_RDWR, 0o666)
        fcntl.flock(fd, fcntl.LOCK_EX)
        self._local.fd = fd
        return True

    def release(self) -> None:
        import fcntl

        fd = self._local.fd
        fcntl.flock(fd, fcntl.LOCK_UN)
        os.close(fd)


def _retry_callback():
    import optuna

    cls = getattr(optuna.storages, "RetryHeartbeatStaleTrialCallback", None) or \
        optuna.storages.RetryFailedTrialCallback
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return cls(max_retry=MAX_RETRY)


def _repair_journal(path: str, lock: Any) -> None:
    """Cut a last line left half-written by a killed process (Optuna cannot append after it)."""
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        return
    with open(path, "rb") as fh:
        fh.seek(-1, os.SEEK_END)
        if fh.read(1) == b"\n":
            return
    lock.acquire()
    try:
        with open(path, "r+b") as fh:
            data = fh.read()
            fh.truncate(data.rfind(b"\n") + 1)
    finally:
        lock.release()


def _journal_storage(path: str, interval: int, grace: int):
    from optuna.storages import JournalStorage
    from optuna.storages._heartbeat import BaseHeartbeat
    from optuna.trial import TrialState

    try:  # Optuna >= 4.0
        from optuna.storages.journal import JournalFileBackend as _Backend
        from optuna.storages.journal._file import get_lock_file
    except ImportError:  # pragma: no cover - Optuna 3.x
        from optuna.storages import JournalFileStorage as _Backend
        from optuna.storages._journal.file import get_lock_file

    class _FlushedBackend(_Backend):
        """Optuna's journal file, each append flushed to the kernel but not fsynced
        (Optuna fsyncs every write: ~4 ms each, most of a study's time). A killed
        process loses nothing; a power cut can lose the last trials, which are rerun."""

        def append_logs(self, logs) -> None:
            import json

            text = "\n".join(json.dumps(log, separators=(",", ":")) for log in logs) + "\n"
            with get_lock_file(self._lock), open(self._file_path, "ab") as f:
                f.write(text.encode("utf-8"))
                f.flush()

    class _HeartbeatJournalStorage(JournalStorage, BaseHeartbeat):
        """Journal storage with Optuna's heartbeat protocol (the heartbeat is a trial
        system attribute; a trial's start time counts as its first heartbeat)."""

        def __init__(self, backend, interval_s: int, grace_s: int, callback) -> None:
            super().__init__(backend)
            self._interval, self._grace, self._callback = interval_s, grace_s, callback
            self._started: set[int] = set()

        def record_heartbeat(self, trial_id: int) -> None:
            if trial_id not in self._started:  # the start time is the first heartbeat
                self._started.add(trial_id)
                return
            try:
                self.set_trial_system_attr(trial_id, _HB_ATTR, time.time())
            except Exception:  # finished or failed as stale meanwhile: nothing to keep alive
                pass

        def _get_stale_trial_ids(self, study_id: int) -> list[int]:
            now = time.time()
            stale = []
            for t in self.get_all_trials(study_id, deepcopy=False, states=(TrialState.RUNNING,)):
                last = t.system_attrs.get(_HB_ATTR)
                if last is None:  # the start time is the first heartbeat
                    last = t.datetime_start.timestamp() if t.datetime_start else now
                if now - float(last) > self._grace:
                    stale.append(t._trial_id)
            return stale

        def get_heartbeat_interval(self) -> int | None:
            return self._interval

        def get_heartbeat_stale_trial_callback(self):
            return self._callback

        def get_failed_trial_callback(self):  # Optuna < 4.9
            return self._callback

    lock = _FlockLock(path + ".lock")
    _repair_journal(path, lock)
    return _HeartbeatJournalStorage(_FlushedBackend(path, lock_obj=lock), interval, grace,
                                    _retry_callback())


def _rdb_class():
    import datetime as _dt

    from optuna.storages import RDBStorage

    class _HeartbeatRDBStorage(RDBStorage):
        """Optuna's RDB storage, where a RUNNING trial that never recorded a heartbeat
        (left by code without heartbeats, or by a process killed before its first one)
        is stale once it is ``heartbeat_interval`` old, instead of never."""

        def _get_stale_trial_ids(self, study_id: int) -> list[int]:
            stale = list(super()._get_stale_trial_ids(study_id))
            try:
                import sqlalchemy.orm as sa_orm
                from optuna.storages._rdb import models
                from optuna.storages._rdb.storage import _create_scoped_session
                from optuna.trial import TrialState

                limit = _dt.timedelta(seconds=self.heartbeat_interval or 0)
                now = _dt.datetime.now()  # datetime_start is written with the client's clock
                with _create_scoped_session(self.scoped_session, True) as session:
                    rows = (session.query(models.TrialModel)
                            .options(sa_orm.selectinload(models.TrialModel.heartbeats))
                            .filter(models.TrialModel.state == TrialState.RUNNING)
                            .filter(models.TrialModel.study_id == study_id).all())
                    stale += [t.trial_id for t in rows if not t.heartbeats
                              and t.datetime_start is not None
                              and now - t.datetime_start > limit]
            except Exception:  # another Optuna layout: keep Optuna's own rule
                pass
            return sorted(set(stale))

    return _HeartbeatRDBStorage


def _rdb_storage(url: str, interval: int, grace: int, attempts: int = 8):
    """RDBStorage with heartbeats. Workers starting together race to create the schema
    (PostgreSQL: a unique violation in its catalogue): such errors are retried."""
    import random


    kw = {"heartbeat_interval": interval, "grace_period": grace}
    url = normalise_url(url)
    for attempt in range(attempts):
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                try:
                    return _rdb_class()(url, heartbeat_stale_trial_callback=_retry_callback(),
                                        **kw)
                except TypeError:  # pragma: no cover - Optuna < 4.9
                    return _rdb_class()(url, failed_trial_callback=_retry_callback(), **kw)
            except Exception as exc:  # bad URL, missing driver, unreachable server, a race
                from sqlalchemy.exc import IntegrityError, ProgrammingError

                if isinstance(exc, (IntegrityError, ProgrammingError)) and attempt < attempts - 1:
                    time.sleep(random.uniform(0.05, 0.3))
                    continue
                msg = " ".join(str(exc).split("\n")[0].split())[:300]
                raise ParameterError(f"storage {redact(url)!r} cannot be opened: "
                                     f"{redact(msg)}") from None
    raise AssertionError("unreachable")  # pragma: no cover


def check_storage(storage: Any) -> None:
    """Reject a storage string that is neither an RDB URL nor a ``.journal`` path (cheap:
    no connection is made), so a study fails before its work, not after it."""
    if storage is None or not isinstance(storage, (str, os.PathLike)):
        return
    s = os.fspath(storage)
    if "://" in s:
        from sqlalchemy.engine import make_url
        from sqlalchemy.exc import ArgumentError

        try:
            make_url(normalise_url(s))
        except (ArgumentError, ValueError) as exc:
            raise ParameterError(f"storage {redact(s)!r} is not a valid RDB URL "
                                 f"({redact(str(exc))[:200]})") from None
        return
    if not s.endswith(".journal"):
        raise ParameterError("storage must be an RDB URL (sqlite:///file.db, postgresql://...) "
                             f"or the path of a journal file ending in .journal (got {redact(s)!r})")
    parent = os.path.dirname(os.path.abspath(s))
    if not os.path.isdir(parent):
        raise ParameterError(f"storage {s!r}: folder {parent!r} does not exist")


def recover_interrupted(study) -> int:
    """For a study with one worker at a time (the strategy and co-design searches):
    trials left RUNNING by an interrupted process are failed and their parameters
    enqueued again, so each is evaluated once. Returns how many. (Studies shared by live
    workers find stale trials by heartbeat instead, see :func:`make_storage`.)"""
    from optuna.trial import TrialState

    stale = study.get_trials(deepcopy=False, states=(TrialState.RUNNING,))
    for tr in stale:
        study.tell(tr.number, state=TrialState.FAIL)
        if tr.params:
            study.enqueue_trial(tr.params, skip_if_exists=False)
    return len(stale)


def make_storage(storage: Any, *, heartbeat_interval_s: int | None = None,
                 grace_period_s: int | None = None):
    """An Optuna storage with heartbeats: ``None`` (in memory), a path ending in
    ``.journal`` (journal file) or an RDB URL; a storage object is returned as is."""
    import optuna

    interval = int(heartbeat_interval_s or HEARTBEAT_INTERVAL_S)
    grace = int(grace_period_s or GRACE_PERIOD_S)
    if storage is None:
        return optuna.storages.InMemoryStorage()
    if not isinstance(storage, (str, os.PathLike)):
        return storage
    s = os.fspath(storage)
    if "://" in s:
        return _rdb_storage(s, interval, grace)
    check_storage(s)
    if s.endswith(".journal"):
        path = os.path.abspath(s)
        k = (path, interval, grace)
        st = _JOURNALS.get(k)
        if st is None or not os.path.isfile(path):  # one replay of the file per process
            st = _JOURNALS[k] = _journal_storage(path, interval, grace)
        return st
    raise AssertionError("unreachable")  # pragma: no cover


def shared_storage(url: str):
    """An Optuna storage for ``url`` that several worker processes write their own studies
    into: SQLite with a long lock timeout (120 s); any other URL as it is (Optuna opens
    it). (Was ``workflows/strategies._storage`` before issue 18.)"""
    import optuna

    if url.startswith("sqlite:"):
        return optuna.storages.RDBStorage(url, engine_kwargs={"connect_args": {"timeout": 120}})
    return url
