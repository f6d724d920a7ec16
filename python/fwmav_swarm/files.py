"""Writing files so that a reader never sees half of one, and reading YAML with errors that name the file.

Every output of the package (summaries, tables, plots, HTML, calibration and measured-data files)
goes through `atomic_path`: the content is written to a temp file beside the target, then renamed
over it (`os.replace`, atomic on one file system); on any error the temp file is removed and the
target is left as it was."""
from __future__ import annotations

import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import yaml


def fsync_path(path: str | Path) -> None:
    """Flushes a file's data (or a folder's entries) to the disk."""
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


@contextmanager
def atomic_path(path: str | Path, durable: bool = False) -> Iterator[Path]:
    """Yields a temp path beside `path` (same suffix, so writers that look at it still work); renamed
    onto `path` when the block ends without error, removed otherwise. Creates the parent folder.
    durable: also sync the temp file before the rename and the folder after it, so that the new
    content survives a power loss (checkpoints)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, name = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}")
    os.close(fd)
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, 0o644)  # mkstemp makes it private
        if durable:
            fsync_path(tmp)
        os.replace(tmp, path)
        if durable:
            fsync_path(path.parent)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_atomic(path: str | Path, data: bytes | str, durable: bool = False) -> Path:
    """Writes bytes or text (UTF-8) to `path` atomically (durable: see atomic_path)."""
    with atomic_path(path, durable=durable) as tmp:
        tmp.write_bytes(data.encode("utf-8") if isinstance(data, str) else data)
    return Path(path)


def write_json_atomic(path: str | Path, obj, **dump_kwargs) -> Path:
    """json.dump(obj, indent=2, **dump_kwargs) to `path` atomically, with a final newline."""
    return write_atomic(path, json.dumps(obj, indent=2, **dump_kwargs) + "\n")


def save_figure_atomic(fig, path: str | Path, dpi: int = 110) -> Path:
    """fig.savefig to `path` atomically (the format follows the suffix)."""
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=dpi)
    return Path(path)


def read_yaml(path: str | Path, error: Callable[[str], Exception]) -> tuple[str, object]:
    """(text, parsed YAML) of `path`. An unreadable file or invalid YAML raises `error(message)`, the
    message saying what went wrong (the caller's error type adds the file name its own way)."""
    try:
        text = Path(path).read_text()
    except OSError as e:
        raise error(f"cannot read: {e.strerror or e}") from None
    try:
        return text, yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise error(f"not valid YAML: {e}") from None
