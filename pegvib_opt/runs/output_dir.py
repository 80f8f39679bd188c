"""Is the output folder writable? Checked before any work (was part of :mod:`._io`
before issue 18, which re-exports :func:`check_output_dir`)."""

from __future__ import annotations

from pathlib import Path

from ..errors import ParameterError

__all__ = ["check_output_dir"]


def check_output_dir(path: str | Path) -> Path:
    """Make sure ``path`` is (or can become) a writable folder, before any work.

    Creates it (with parents) and writes and removes a probe file, so a parent that
    is a file, a read-only file system or a folder without write permission is one
    :class:`ParameterError` line naming the folder and the cause.
    """
    import errno
    import os
    import tempfile

    if str(path).strip() == "":
        raise ParameterError("output folder must not be empty (got ''); give a folder, "
                             "e.g. --out results/run1")
    p = Path(path)
    for anc in (p, *p.parents):
        if anc.exists():
            if not anc.is_dir():
                what = "is" if anc == p else f"is inside {str(anc)!r}, which is"
                raise ParameterError(f"output folder {str(p)!r} {what} a file, not a folder")
            break
    try:
        p.mkdir(parents=True, exist_ok=True)
        fd, probe = tempfile.mkstemp(prefix=".write-probe-", dir=p)
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        cause = {errno.EROFS: "is on a read-only file system",
                 errno.EACCES: "is not writable (permission denied)",
                 errno.EPERM: "is not writable (operation not permitted)",
                 errno.ENOSPC: "is on a full file system",
                 errno.ENOTDIR: "has a file where a folder should be"}.get(
                     exc.errno, f"cannot be written ({exc.strerror})")
        raise ParameterError(f"output folder {str(p)!r} {cause}") from None
    return p
