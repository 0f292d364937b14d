"""`scenegen dataset`: render every sequence of a dataset plan, in parallel processes or on a Ray cluster."""

from __future__ import annotations

import sys

HELP = "render a dataset plan (many sequences) in parallel, locally or on a Ray cluster"


def add_arguments(parser) -> None:
    parser.add_argument("--plan", required=True, metavar="FILE", help="dataset plan (TOML), e.g. plans/tiny.toml")
    parser.add_argument("--out", required=True, metavar="DIR", help="dataset folder (dataset.json, sequences/, logs/)")
    parser.add_argument("--workers", type=int, default=None, metavar="N",
                        help="local worker processes, one sequence each at a time (default: one per core)")
    parser.add_argument("--ray", dest="ray_address", default=None, metavar="ADDRESS",
                        help="run the tasks on Ray: 'local' (start Ray inside this command), 'auto' (the cluster "
                             "this machine belongs to) or a cluster address; --out must be on a file system "
                             "every node sees")
    parser.add_argument("--retries", type=int, default=2, metavar="N",
                        help="how often a failed sequence is tried again before it is reported (default: 2)")
    parser.add_argument("--tasks-per-process", type=int, default=None, metavar="N",
                        help="sequences a worker process renders one after another before a fresh process takes "
                             "over (default: 50; 1 starts a process per sequence); the files are the same")
    parser.add_argument("--dry-run", action="store_true",
                        help="print the task list and a time estimate from a quick calibration render; write nothing")


def _log(line: str) -> None:
    print(line, file=sys.stderr, flush=True)


def run(args) -> int:
    from render.dataset.build import TASKS_PER_PROCESS

    tasks_per_process = TASKS_PER_PROCESS if args.tasks_per_process is None else args.tasks_per_process
    if args.dry_run:
        from render.dataset.dry_run import dry_run

        dry_run(args.plan, args.out, workers=args.workers, ray_address=args.ray_address, log=_log,
                tasks_per_process=tasks_per_process)
        return 0
    from render.dataset import build_dataset

    build_dataset(args.plan, args.out, workers=args.workers, ray_address=args.ray_address, retries=args.retries,
                  log=_log, tasks_per_process=tasks_per_process)
    return 0
