"""Shared writer of docs/performance.md: every benchmark owns one section between HTML comment markers
and rewrites only that section, so that `bench_engine.py` and `bench_env.py` do not delete each other's
results.

    write_section(DOC, "engine", markdown_text)     # <!-- BEGIN engine --> ... <!-- END engine -->

Sections keep their order in the file; a new section is appended. Text outside every section is
kept, except that a writer may pass `replaces_unmarked=True` to replace text that it wrote before the
markers existed (bench_engine.py's old whole-file output); the `# Performance` title stays on top.
The file is written to a temp file and renamed (never half-written).
"""
from __future__ import annotations

import os
import re
from pathlib import Path

TITLE = "# Performance"


def _markers(name: str) -> tuple[str, str]:
    return f"<!-- BEGIN {name} (written by benchmarks; edit the script, not this section) -->", f"<!-- END {name} -->"


def write_section(path: Path, name: str, body: str, replaces_unmarked: bool = False) -> None:
    if not re.fullmatch(r"[A-Za-z_][\w-]*", name):
        raise ValueError(f"section name: expected an identifier, got {name!r}")
    path = Path(path)
    begin, end = _markers(name)
    block = f"{begin}\n{body.strip()}\n{end}"
    old = path.read_text() if path.exists() else ""
    pat = re.compile(re.escape(begin) + r".*?" + re.escape(end), re.S)
    if pat.search(old):
        new = pat.sub(lambda _m: block, old, count=1)
    else:
        if replaces_unmarked:
            keep = re.findall(r"<!-- BEGIN [\w-]+ .*?-->.*?<!-- END [\w-]+ -->", old, re.S)
            new = "\n\n".join([TITLE, block] + keep)
        else:
            new = (old.rstrip() + "\n\n" + block) if old.strip() else f"{TITLE}\n\n{block}"
    if not new.lstrip().startswith(TITLE):
        new = f"{TITLE}\n\n{new.lstrip()}"
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    tmp.write_text(new.rstrip() + "\n")
    os.replace(tmp, path)
