"""Progress of long stages (demos, training, evaluation, bench) where users look.

On a terminal it is a live tqdm bar. When the output is captured (a log file, CI, ``nohup``) a bar
would print nothing readable, so a plain line is written instead every ``interval`` seconds and at
the end: ``[desc] done/total (pct) | rate | ETA | key=value ...``. A background timer keeps the
lines coming while one unit of work takes longer than the interval (a hard evaluation episode).
"""

from __future__ import annotations

import sys
import threading
import time
from collections.abc import Mapping
from typing import Any, TextIO

LOG_INTERVAL_S = 30.0


def _duration(seconds: float) -> str:
    s = int(round(max(0.0, seconds)))
    h, rem = divmod(s, 3600)
    m, s = divmod(rem, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class Progress:
    """``update(n)`` after each unit of work, ``set_postfix`` for the latest figures, ``close`` at the
    end (or use it as a context manager). ``enabled=False`` prints nothing."""

    def __init__(
        self,
        total: int,
        desc: str,
        unit: str = "it",
        *,
        initial: int = 0,
        enabled: bool = True,
        interval: float = LOG_INTERVAL_S,
        stream: TextIO | None = None,
        tty: bool | None = None,
        clock: Any = time.monotonic,
    ) -> None:
        self.total, self.desc, self.unit = int(total), desc, unit
        self.n = self.start_n = int(initial)
        self.enabled, self.interval = enabled, interval
        self.stream = stream if stream is not None else sys.stderr
        self.clock = clock
        self.t0 = self.last = clock()
        self.postfix: dict[str, str] = {}
        self.closed = False
        self.lock = threading.Lock()
        self.stop = threading.Event()
        is_tty = tty if tty is not None else bool(getattr(self.stream, "isatty", lambda: False)())
        self.bar = None
        if enabled and is_tty:
            import tqdm

            self.bar = tqdm.tqdm(
                total=self.total, initial=self.n, desc=desc, unit=unit, file=self.stream, dynamic_ncols=True
            )
        elif enabled and interval > 0:
            threading.Thread(target=self._heartbeat, daemon=True).start()

    def _heartbeat(self) -> None:
        while not self.stop.wait(self.interval / 3):
            if self.clock() - self.last >= self.interval:
                self._line()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def set_postfix(self, values: Mapping[str, Any]) -> None:
        self.postfix = {k: str(v) for k, v in values.items()}
        if self.bar is not None:
            self.bar.set_postfix(self.postfix, refresh=False)

    def update(self, n: int = 1) -> None:
        self.n += n
        if self.bar is not None:
            self.bar.update(n)
        elif self.enabled and self.clock() - self.last >= self.interval:
            self._line()

    def line(self) -> str:
        """The plain progress line as it would be printed now."""
        elapsed = self.clock() - self.t0
        done = self.n - self.start_n
        rate = done / elapsed if elapsed > 0 else 0.0
        parts = [f"[{self.desc}] {self.n}/{self.total} {self.unit}"]
        if self.total > 0:
            parts[0] += f" ({100.0 * self.n / self.total:.0f}%)"
        parts.append(f"{rate:.2f} {self.unit}/s" if rate >= 0.1 else f"{60 * rate:.2f} {self.unit}/min")
        parts.append(f"elapsed {_duration(elapsed)}")
        if rate > 0 and self.n < self.total:
            parts.append(f"ETA {_duration((self.total - self.n) / rate)}")
        parts += [f"{k}={v}" for k, v in self.postfix.items()]
        return " | ".join(parts)

    def _line(self) -> None:
        with self.lock:
            self.last = self.clock()
            print(self.line(), file=self.stream, flush=True)

    def close(self) -> None:
        if self.closed:
            return
        self.closed = True
        self.stop.set()
        if self.bar is not None:
            self.bar.close()
        elif self.enabled:
            self._line()
