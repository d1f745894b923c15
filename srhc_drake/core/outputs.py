"""Output paths of the command line: checked before anything is computed, written atomically.

:func:`check_output` answers, before a sub-command computes anything, whether a path given with
``--json``, ``--markdown``, ``--svg``, ``--png``, ``--out`` ... can be written: the path itself must
not be an existing directory (for a file) or an existing non-directory (for a directory), nor a
device or FIFO (``/dev/full``, ``/dev/null``); its nearest existing ancestor must be a directory
(not a regular file) that this process may write into (``os.access``, which also sees a read-only
file system); the name must fit the file system's limits; a figure's suffix must be a format that
matplotlib writes. Nothing is created by the check, so a refused command leaves nothing behind.

:func:`write_text`, :func:`write_bytes` and :func:`save_figure` write through a temporary file in
the same directory, flushed and fsynced, then ``os.replace``-d onto the target: a reader sees the
old file or the whole new one, never a partial or 0-byte file; on failure the temporary is
removed. A full disk raises :class:`~srhc_drake.core.errors.ResourceError` (exit status 3), any other
write failure :class:`~srhc_drake.core.errors.InputError` naming the flag (exit status 2).
"""

from __future__ import annotations

import errno
import os
import stat
import tempfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import TYPE_CHECKING, Any, BinaryIO

from srhc_drake.core.errors import InputError, ResourceError

if TYPE_CHECKING:
    from matplotlib.figure import Figure
__all__ = [
    "check_output",
    "FIGURE_SUFFIXES",
    "save_figure",
    "write_bytes",
    "write_text",
]

#: formats matplotlib writes (``FigureCanvasBase.get_supported_filetypes`` of the Agg backend)
FIGURE_SUFFIXES = (
    ".png",
    ".pdf",
    ".svg",
    ".svgz",
    ".eps",
    ".ps",
    ".jpg",
    ".jpeg",
    ".tif",
    ".tiff",
    ".webp",
    ".pgf",
    ".raw",
    ".rgba",
)


def _short(path: object, limit: int = 240) -> str:
    """The path as given, or its last ``limit − 3`` characters after "..." when longer (the end
    names the file)."""
    text = str(path)
    return text if len(text) <= limit else "..." + text[-(limit - 3) :]


def check_output(
    path: str | os.PathLike,
    field: str,
    *,
    kind: str = "file",
    suffixes: Iterable[str] | None = None,
) -> Path:
    """Raise :class:`InputError` naming ``field`` unless ``path`` can be written as ``kind``
    (``"file"`` or ``"dir"``); ``suffixes``: the accepted file suffixes (lower case). Returns the
    path. Creates nothing."""
    text = str(path)
    if not text or "\0" in text:
        raise InputError(field, "needs a path")
    p = Path(text)
    try:
        max_name = os.pathconf("/", "PC_NAME_MAX")
        max_path = os.pathconf("/", "PC_PATH_MAX")
    except (OSError, ValueError):
        max_name, max_path = 255, 4096
    if len(os.fsencode(text)) >= max_path or any(
        len(os.fsencode(part)) > max_name for part in p.parts
    ):
        raise InputError(field, f"path too long: {_short(text)}")
    try:
        st = os.stat(p)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        st = None  # reported below, at the ancestor that is a file
    except OSError as exc:
        raise InputError(field, f"cannot write {_short(text)}: {exc.strerror}") from None
    if st is not None:
        if kind == "file":
            if stat.S_ISDIR(st.st_mode):
                raise InputError(field, f"{_short(text)} is a directory, not a file")
            if not stat.S_ISREG(st.st_mode):
                raise InputError(field, f"{_short(text)} is not a regular file (a device or FIFO)")
            if not os.access(p, os.W_OK):
                raise InputError(field, f"{_short(text)} is not writable")
        elif not stat.S_ISDIR(st.st_mode):
            raise InputError(field, f"{_short(text)} exists and is not a directory")
        elif not os.access(p, os.W_OK | os.X_OK):
            raise InputError(field, f"directory {_short(text)} is not writable")
    if suffixes is not None and p.suffix.lower() not in suffixes:
        raise InputError(
            field,
            f"unknown file type {p.suffix or '(none)'!r} of {_short(text)}; use one of "
            + ", ".join(suffixes),
        )
    # the nearest existing ancestor: a writable directory
    parent = p.absolute().parent
    while True:
        try:
            pst = os.stat(parent)
            break
        except FileNotFoundError:
            parent = parent.parent
        except NotADirectoryError:
            parent = parent.parent
        except OSError as exc:
            raise InputError(field, f"cannot write {_short(text)}: {exc.strerror}") from None
    if not stat.S_ISDIR(pst.st_mode):
        raise InputError(field, f"{_short(text)} lies under {_short(parent)}, which is a file")
    if not os.access(parent, os.W_OK | os.X_OK):
        why = "a read-only file system" if _read_only(parent) else "not writable"
        raise InputError(field, f"cannot write under {_short(parent)}: {why}")
    return p


def _read_only(path: Path) -> bool:
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except OSError:
        return False


def _fail(exc: OSError, field: str, path: Path) -> Exception:
    if exc.errno in (errno.ENOSPC, errno.EDQUOT):
        return ResourceError(field, f"no space left writing {_short(path)} (free space and rerun)")
    return InputError(field, f"cannot write {_short(path)}: {exc.strerror or exc}")


def _atomic(path: str | os.PathLike, field: str, write: Callable[[BinaryIO], object]) -> Path:
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name[:200]}.", suffix=".tmp")
        with os.fdopen(fd, "wb") as fh:
            write(fh)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        raise _fail(exc, field, path) from None
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass
    return path


def write_bytes(path: str | os.PathLike, data: bytes, field: str = "output") -> Path:
    """Write ``data`` to ``path`` atomically (module docstring)."""
    return _atomic(path, field, lambda fh: fh.write(data))


def write_text(path: str | os.PathLike, text: str, field: str = "output") -> Path:
    """Write ``text`` (UTF-8) to ``path`` atomically (module docstring)."""
    return write_bytes(path, text.encode("utf-8"), field)


def save_figure(fig: Figure, path: str | os.PathLike, field: str = "--png", **kwargs: Any) -> Path:
    """``fig.savefig`` to ``path`` atomically, in the format named by its suffix."""
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".") or "png"
    return _atomic(path, field, lambda fh: fig.savefig(fh, format=fmt, **kwargs))
