"""Progress over all the tasks of a dataset run: sequences done, frames per second, ETA."""

from __future__ import annotations

import time


def clock(seconds: float) -> str:
    seconds = int(round(seconds))
    h, rest = divmod(seconds, 3600)
    return f"{h}:{rest // 60:02d}:{rest % 60:02d}" if h else f"{rest // 60}:{rest % 60:02d}"


class Progress:
    """Counts what this run rendered (sequences already complete at the start are counted, not timed)."""

    def __init__(self, total_sequences: int, total_frames: int, log, skipped_sequences: int = 0,
                 skipped_frames: int = 0):
        self.total_sequences, self.total_frames, self.log = total_sequences, total_frames, log
        self.done_sequences, self.done_frames = skipped_sequences, skipped_frames
        self.failed = 0
        self.frames_this_run = 0
        self.start = time.perf_counter()

    def rate(self) -> float:
        """Frames per second rendered by this run so far (all workers together)."""
        elapsed = time.perf_counter() - self.start
        return self.frames_this_run / elapsed if elapsed > 0 else 0.0

    def line(self) -> str:
        rate = self.rate()
        left = self.total_frames - self.done_frames
        eta = clock(left / rate) if rate > 0 else "?"
        failed = f", {self.failed} failed" if self.failed else ""
        return (f"[dataset] {self.done_sequences}/{self.total_sequences} sequences{failed}, "
                f"{self.done_frames}/{self.total_frames} frames, {rate:.2f} frames/s, ETA {eta}")

    def finished(self, name: str, frames: int, seconds: float) -> None:
        self.done_sequences += 1
        self.done_frames += frames
        self.frames_this_run += frames
        self.log(f"{self.line()}  ({name}: {frames} frames in {seconds:.1f} s)")

    def gave_up(self, name: str, seed: int, error: str) -> None:
        self.failed += 1
        self.log(f"[dataset] {name} (seed {seed}) FAILED: {error}")
