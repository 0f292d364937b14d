"""The one exception type for mistakes a person can fix: the CLI prints its sentence and exits 2."""

from __future__ import annotations

import sys


class UserError(Exception):
    """Bad input (flag, file, request). The message is one sentence naming the thing and the fix."""

    exit_code = 2


def run_script(main) -> None:
    """Run a script's main() (a bench script's): its return value is the exit status, and a UserError is its one
    sentence on stderr and exit status 2, as for the `scenegen` commands."""
    try:
        status = main()
    except UserError as exc:
        print(f"error: {exc}", file=sys.stderr)
        sys.exit(exc.exit_code)
    sys.exit(status or 0)
