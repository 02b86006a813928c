"""The progress of a sweep on stderr: runs done, failed, time so far and an estimate of the rest."""

import sys
import time

QUIET_SECONDS = 10.0  # at most one line this often when stderr is not a terminal (a log file)


def _duration(seconds: float) -> str:
    seconds = round(seconds)
    if seconds < 60:
        return f"{seconds} s"
    if seconds < 3600:
        return f"{seconds // 60} min {seconds % 60:02d} s"
    return f"{seconds // 3600} h {seconds // 60 % 60:02d} min"


class Progress:
    """Shown on one line, rewritten, at a terminal; elsewhere a line every QUIET_SECONDS.
    The estimate is the mean time per run so far times the runs left."""

    def __init__(self, total: int, shown: bool = True, stream=None):
        self.total, self.shown, self.stream = total, shown, stream or sys.stderr
        self.tty = self.stream.isatty()
        self.start = self.last = time.perf_counter()
        self.done = self.failed = 0

    def line(self) -> str:
        elapsed = time.perf_counter() - self.start
        left = self.total - self.done
        left = f", about {_duration(elapsed / self.done * left)} left" if self.done and left else ""
        return f"  {self.done}/{self.total} runs done, {self.failed} failed, {_duration(elapsed)}{left}"

    def update(self, failed: bool) -> None:
        """One more run has come back (failed: with an error)."""
        self.done += 1
        self.failed += failed
        now = time.perf_counter()
        if not self.shown or not (self.tty or now - self.last >= QUIET_SECONDS or self.done == self.total):
            return
        self.last = now
        end = "\n" if not self.tty or self.done == self.total else ""
        print(f"\r{self.line()}", end=end, file=self.stream, flush=True)
