"""Child processes that die with their parent: a killed dataset run or report leaves no worker behind.

A worker started by a process that is then killed (SIGKILL, or SIGTERM, whose default action ends Python
without running its clean-up) would otherwise be handed to init and go on rendering or training to the
end, writing into folders its parent no longer owns. Linux's PR_SET_PDEATHSIG asks the kernel to kill
the child when its parent goes; neither multiprocessing nor subprocess offers it, hence ctypes.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys

_PR_SET_PDEATHSIG = 1


def die_with_parent(parent_pid: int) -> None:
    """Ask Linux to kill this process when its parent dies (elsewhere: nothing), then check the parent is
    still the one that started it: if it died before prctl took effect, exit now."""
    try:
        ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
    except (OSError, AttributeError):
        pass
    if os.getppid() != parent_pid:
        sys.exit(3)

