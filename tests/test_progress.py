"""Progress on standard error: plain lines every interval when it is not a terminal (logs, CI,
schedulers), a tqdm bar on a terminal."""
from __future__ import annotations

import io
import time

from fwmav_swarm.progress import LogProgress, progress_bar


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_not_a_terminal_gives_plain_lines_at_most_every_interval():
    out = io.StringIO()
    bar = progress_bar(100.0, desc="pollination", unit="sim s", file=out, bar_format="ignored")
    assert isinstance(bar, LogProgress)
    bar.interval_s = 0.05
    for k in range(200):                 # 200 updates in ~0.2 s: a handful of lines, not 200
        bar.n = k * 0.5
        bar.set_postfix_str(f"pollinated {k}/120", refresh=False)
        bar.refresh()
        time.sleep(0.001)
    bar.close()
    lines = out.getvalue().splitlines()
    assert 2 <= len(lines) <= 12, lines
    assert "\r" not in out.getvalue()
    assert lines[-1].startswith("pollination: 99.5/100.0 sim s (100 %)") and "pollinated 199/120" in lines[-1]


def test_a_terminal_gets_the_tqdm_bar():
    from tqdm import tqdm
    bar = progress_bar(10, desc="x", unit="it", file=_Tty())
    assert isinstance(bar, tqdm)
    bar.close()


def test_log_lines_say_the_time_left_from_the_work_done():
    out = io.StringIO()
    bar = LogProgress(100.0, desc="sweep", unit="% of the work", file=out, initial=20.0)
    bar.t0 -= 30.0                       # 30 s elapsed for the 20 -> 50 done here: 50 left take 50 s
    bar.n = 50.0
    line = bar._line()
    assert "50.0/100.0 % of the work (50 %), 30 s elapsed, about 50 s left" in line, line
    bar.n = 100.0
    assert "left" not in bar._line()
    assert "left" not in LogProgress(10, file=out)._line()          # nothing done yet: no estimate
