"""The one `scenegen` command line: a table of sub-commands, each in its own module, imported lazily.

A command module exposes ``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.
Mistakes a person can fix raise :class:`scenegen.errors.UserError`: the CLI prints the sentence and
exits 2, never a traceback.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import sys

from scenegen.errors import UserError

# name -> (module, one-line help). Modules are imported only when their command runs, so that
# `scenegen render` does not pay for torch and `scenegen train` does not pay for bpy.
COMMANDS: dict[str, tuple[str, str]] = {
    "render": ("scenegen.commands.render", "render a sequence (RGB + exact depth) of a generated world"),
    "build": ("scenegen.commands.build", "generate a world only and write it as a mesh (.glb)"),
    "dataset": ("scenegen.commands.dataset", "render a dataset plan (many sequences) in parallel, locally or on Ray"),
    "compare-engines": ("render.compare", "render the same frames with Cycles and Mitsuba and compare depth"),
    "import-real": ("train.import_real", "turn a folder of photos or a video into a sequence folder"),
    "train": ("train.cli_train", "train the self-supervised depth network"),
    "predict": ("train.cli_predict", "predict depth for a folder of images"),
    "adapt": ("train.cli_adapt", "update a model on a stream of frames as they arrive (self-improvement)"),
    "export": ("train.cli_export", "export a checkpoint to ONNX"),
    "eval": ("eval.cli_eval", "evaluate a checkpoint against ground-truth depth"),
    "gt-real": ("eval.cli_gt_real", "structure from motion -> sparse depth ground truth for a real sequence"),
    "match-real": ("eval.cli_match", "measure real photos and write a dataset plan that matches their camera and flights"),
    "baseline-sgbm": ("eval.cli_sgbm", "classical stereo (OpenCV SGBM) baseline on consecutive frames"),
    "report": ("eval.cli_report", "run a domain-gap plan and write the report"),
    "realism": ("eval.realism.cli", "measure synthetic frames against real photos: FWD, classifier test, statistics"),
    "check": ("render.check", "validate a sequence folder or a dataset, file by file"),
}


# A full disk or a folder that may not be written is the machine's state, not a bug: one sentence, exit 2.
_STORAGE_ERRORS = {errno.ENOSPC, errno.EDQUOT, errno.EFBIG, errno.EROFS, errno.EACCES, errno.EPERM}


def _storage_sentence(exc: OSError) -> str:
    where = f" {exc.filename}" if exc.filename else ""
    if exc.errno in (errno.ENOSPC, errno.EDQUOT, errno.EFBIG):
        return (f"the disk is full ({exc.strerror}) writing{where}; free some space and run the same command "
                f"again (every file finished so far is kept)")
    return f"cannot write or read{where} ({exc.strerror}); choose another --out or fix the permissions"


class _Parser(argparse.ArgumentParser):
    """argparse that reports a bad flag as one sentence and exit code 2, without the usage block."""

    def error(self, message):  # noqa: D401 - argparse API
        self.exit(2, f"{self.prog}: error: {message} (see `{self.prog} --help`)\n")


def _top_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="scenegen", description=__doc__.splitlines()[0],
                     formatter_class=argparse.RawDescriptionHelpFormatter,
                     epilog="commands:\n" + "\n".join(f"  {n:16s} {h}" for n, (_, h) in COMMANDS.items()))
    parser.add_argument("command", choices=list(COMMANDS), metavar="COMMAND", help="one of the commands below")
    return parser


def main(argv: list[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    top = _top_parser()
    if not argv or argv[0] in ("-h", "--help"):
        top.print_help()
        return 0 if argv else 2
    name = argv[0]
    if name not in COMMANDS:
        top.error(f"unknown command {name!r}; choose one of {', '.join(COMMANDS)}")
    module_name, help_line = COMMANDS[name]
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as exc:
        print(f"scenegen {name}: error: this command needs the Python package {exc.name!r}, which is not "
              f"installed; run the README's set-up command", file=sys.stderr)
        return 2
    parser = _Parser(prog=f"scenegen {name}", description=help_line)
    module.add_arguments(parser)
    args = parser.parse_args(argv[1:])
    try:
        return int(module.run(args) or 0)
    except UserError as exc:
        print(f"scenegen {name}: error: {exc}", file=sys.stderr)
        return exc.exit_code
    except OSError as exc:
        if exc.errno not in _STORAGE_ERRORS:
            raise
        print(f"scenegen {name}: error: {_storage_sentence(exc)}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print(f"scenegen {name}: interrupted; what was written so far is kept (run again to resume)",
              file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
