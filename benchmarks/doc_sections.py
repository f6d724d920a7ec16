"""Marker-delimited sections of a Markdown file, so that several benchmarks can each rewrite their own
part of docs/performance.md without deleting the others':

    <!-- BEGIN bench_engine -->
    ...written by benchmarks/bench_engine.py...
    <!-- END bench_engine -->

`replace_section(path, name, text)` replaces the section `name` (or appends it when it is not there)
and leaves everything else as it was; the file is written to a temp file, then renamed.
"""
from __future__ import annotations

import os
import re
from pathlib import Path


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- BEGIN {name} -->", f"<!-- END {name} -->"


def replace_section(path: Path, name: str, text: str) -> None:
    path = Path(path)
    begin, end = _markers(name)
    block = f"{begin}\n{text.strip()}\n{end}\n"
    old = path.read_text() if path.exists() else ""
    pat = re.compile(re.escape(begin) + r".*?" + re.escape(end) + r"\n?", re.S)
    if pat.search(old):
        new = pat.sub(lambda _: block, old, count=1)
    else:
        new = (old.rstrip("\n") + "\n\n" if old.strip() else "") + block
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(new)
    os.replace(tmp, path)
