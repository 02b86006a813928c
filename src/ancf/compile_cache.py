"""Numba's compiled kernels: where their cache lives, and when they are compiled (watched and timed).

ancf's kernels are compiled by Numba on their first use and cached on disk (``cache=True``): the
first run on a machine, or the first after an edit of ancf, compiles for up to a minute or so for
each kind of model (element types present, banded or sparse solver, statics or dynamics); later
runs load them from the cache in a fraction of a second.

- `configure_cache_dir` runs first in ``ancf/__init__``, before Numba is imported: when the
  package's own directory is not writable (a read-only install) and NUMBA_CACHE_DIR is not set,
  it points NUMBA_CACHE_DIR at a user cache directory, or, if that is not writable either, at a
  temporary one (compiled on every run; `NOTICE` says so).
- `CompileWatch` sees Numba's compilations (there are none when everything comes from the cache),
  calls back when the first starts, and adds up the time spent in them.

Compiling ahead is ancf.warm_up's. This module imports nothing heavy (nor anything of ancf):
ancf/__init__ imports it before anything else.
"""

import os
import sys
import time
from pathlib import Path

NOTICE: str | None = None  # why the kernels are compiled on every run, if they are


def _can_write(path: Path) -> bool:
    """Whether files can be written in the directory `path`, or it can be created (its nearest
    existing ancestor is a writable directory). Nothing is created."""
    path = Path(path)
    while not path.exists():
        if path.parent == path:
            return False
        path = path.parent
    return path.is_dir() and os.access(path, os.W_OK | os.X_OK)


def user_cache_dir(environ=os.environ) -> Path:
    """$XDG_CACHE_HOME/ancf, or ~/.cache/ancf (XDG_CACHE_HOME unset or not an absolute path)."""
    base = environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):
        base = os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "ancf"


def configure_cache_dir(package_dir, environ=os.environ) -> str | None:
    """Set NUMBA_CACHE_DIR in `environ` if Numba could not cache next to the package's sources.

    Nothing changes when NUMBA_CACHE_DIR is set or the package's __pycache__ is writable (Numba's
    default, next to the sources). Otherwise the cache goes to user_cache_dir(); if that cannot be
    written either, to a temporary directory removed at exit, and the notice returned (also kept in
    NOTICE) says that the kernels are compiled on every run.
    """
    global NOTICE
    if environ.get("NUMBA_CACHE_DIR"):
        return None
    package_dir = Path(package_dir)
    if _can_write(package_dir / "__pycache__"):
        return None
    user = user_cache_dir(environ)
    if _can_write(user):
        _set_cache_dir(str(user), environ)
        return None
    import atexit
    import shutil
    import tempfile

    try:
        temporary = tempfile.mkdtemp(prefix="ancf-kernels-")
    except OSError:
        return None  # nowhere to write: Numba's own fallback (~/.cache/numba) is all that is left
    atexit.register(shutil.rmtree, temporary, ignore_errors=True)
    _set_cache_dir(temporary, environ)
    NOTICE = (
        f"no writable cache directory for the kernels (neither {package_dir / '__pycache__'} nor {user}): "
        "they are compiled on every run (set NUMBA_CACHE_DIR to a writable directory to keep them)"
    )
    return NOTICE


def _set_cache_dir(path: str, environ) -> None:
    """NUMBA_CACHE_DIR = path, also in Numba's configuration if something imported Numba already."""
    environ["NUMBA_CACHE_DIR"] = path
    config = sys.modules.get("numba.core.config")
    if config is not None and environ is os.environ:
        config.CACHE_DIR = path


class CompileWatch:
    """Numba's compilations while active (a context manager). Numba compiles only what its cache
    does not have, so `count` == 0 means that everything came from the cache (or was compiled
    earlier in this process). on_first() is called when the first compilation starts."""

    def __init__(self, on_first=None):
        self.on_first = on_first
        self.count = 0  # outermost compilations (each compiles the functions it calls too)
        self.seconds = 0.0  # time spent in them
        self._depth = 0
        self._started = 0.0
        self._listener = None

    def __enter__(self):
        from numba.core import event

        watch = self

        class Listener(event.Listener):
            def on_start(self, ev):
                if watch._depth == 0:
                    if watch.count == 0 and watch.on_first is not None:
                        watch.on_first()
                    watch.count += 1
                    watch._started = time.perf_counter()
                watch._depth += 1

            def on_end(self, ev):
                watch._depth -= 1
                if watch._depth == 0:
                    watch.seconds += time.perf_counter() - watch._started

        self._listener = Listener()
        event.register("numba:compile", self._listener)
        return self

    def __exit__(self, *exc):
        from numba.core import event

        event.unregister("numba:compile", self._listener)
        return False

    def compiled_since(self, seconds_before: float) -> float:
        """Time spent compiling since `seconds` was seconds_before (for a timed stretch)."""
        return self.seconds - seconds_before
