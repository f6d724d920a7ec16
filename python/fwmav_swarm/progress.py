"""Progress of long runs on standard error: a tqdm bar redrawn in place on a terminal; a plain line
every `interval_s` of wall time (and one at the end) when standard error is a log file, CI or a
scheduler, so that a 600 s run does not write hundreds of bar lines to the log."""
from __future__ import annotations

import sys
import time

LOG_INTERVAL_S = 30.0   # [s] wall time between two plain progress lines


class LogProgress:
    """The part of tqdm's interface the package uses (update, n, set_postfix_str, refresh, close),
    printing `desc: n/total unit (p %), elapsed, about ... s left, postfix` as a plain line at most
    every interval_s (the time left: the elapsed time scaled by the work left over the work done since
    the start, as tqdm's estimate)."""

    def __init__(self, total: float, desc: str = "", unit: str = "it", file=None, interval_s: float = LOG_INTERVAL_S,
                 initial: float = 0, **_ignored):
        self.total, self.desc, self.unit = total, desc, unit
        self.file = file if file is not None else sys.stderr
        self.interval_s = float(interval_s)
        self.n = initial
        self.initial = initial
        self.postfix = ""
        self.t0 = time.perf_counter()
        self._last = self.t0
        self._closed = False

    def _line(self) -> str:
        pct = f" ({100.0 * self.n / self.total:.0f} %)" if self.total else ""
        el = time.perf_counter() - self.t0
        n = f"{self.n:.1f}" if isinstance(self.n, float) else f"{self.n}"
        tot = f"{self.total:.1f}" if isinstance(self.total, float) else f"{self.total}"
        done = self.n - self.initial
        eta = (f", about {el * (self.total - self.n) / done:.0f} s left" if done > 0 and self.total and self.n < self.total
               else "")
        return (f"{self.desc}: {n}/{tot} {self.unit}{pct}, {el:.0f} s elapsed{eta}"
                + (f", {self.postfix}" if self.postfix else ""))

    def _maybe_print(self, force: bool = False) -> None:
        now = time.perf_counter()
        if force or now - self._last >= self.interval_s:
            print(self._line(), file=self.file, flush=True)
            self._last = now

    def update(self, k: float = 1) -> None:
        self.n += k
        self._maybe_print()

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        self.postfix = s
        if refresh:
            self._maybe_print()

    def refresh(self) -> None:
        self._maybe_print()

    def close(self) -> None:
        if not self._closed:
            self._closed = True
            self._maybe_print(force=True)


def progress_bar(total: float, desc: str = "", unit: str = "it", file=None, **tqdm_kwargs):
    """A tqdm bar when `file` (default standard error) is a terminal, else a LogProgress."""
    f = file if file is not None else sys.stderr
    if getattr(f, "isatty", lambda: False)():
        from tqdm import tqdm
        return tqdm(total=total, desc=desc, unit=unit, file=f, **tqdm_kwargs)
    return LogProgress(total, desc=desc, unit=unit, file=f, initial=tqdm_kwargs.get("initial", 0))
