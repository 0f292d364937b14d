"""Shared tools of the fault-injection suite: folder checksums, in-process CLI runs, bad-input assertions, a
child process's output read on a thread."""

from __future__ import annotations

import hashlib
import queue
import sys
import threading
from pathlib import Path

from scenegen.cli import main


def tree_digest(root: Path) -> dict[str, str]:
    """sha256 of every file under root (hidden ones too), by path relative to root; a file: {"": sha}."""
    root = Path(root)
    if root.is_file():
        return {"": hashlib.sha256(root.read_bytes()).hexdigest()}
    return {p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(root.rglob("*")) if p.is_file()}


def run_cli(argv: list[str], capsys) -> tuple[int, str, str]:
    """scenegen.cli.main(argv) in this process: (exit code, stdout, stderr); argparse's exits included."""
    capsys.readouterr()
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 2
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_clear_sentence(code: int, err: str) -> str:
    """The contract for bad input: non-zero exit, no traceback, one line on stderr that names the command."""
    line = err.strip()
    assert code != 0, "bad input was accepted"
    assert "Traceback" not in err, err
    assert len(line.splitlines()) == 1, f"expected one line on stderr, got:\n{err}"
    assert line.startswith("scenegen"), line
    return line


def python() -> str:
    return sys.executable


def lines_on_a_thread(stream) -> tuple[queue.Queue, threading.Thread]:
    """Read stream (a child process's text output) on a started thread: each line is put on the queue, then None
    once the stream ends (the process exited), so that a test can wait for a line and a deadline at once."""
    lines: queue.Queue = queue.Queue()

    def read_lines():
        for line in stream:
            lines.put(line)
        lines.put(None)

    reader = threading.Thread(target=read_lines)
    reader.start()
    return lines, reader
