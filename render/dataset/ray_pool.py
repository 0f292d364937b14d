"""The Ray executor: Ray actors with the plan's resources declared, each driving one long-lived worker process.

As many actors as the cluster has room for at the start (CPUs // the plan's CPUs per task); each renders
one task at a time in its own worker process (render.dataset.worker), kept for many tasks like the local
pool's. An actor that died (its node went away) is replaced, and its task is retried like any failure.

``--ray local`` starts a Ray instance inside the command; ``--ray auto`` joins the cluster this machine
belongs to (``ray start``); any other value is a cluster address. The dataset folder must be on a file
system that every node sees at the same path, and every node must have the project installed.
"""

from __future__ import annotations

import logging
from pathlib import Path

from render.dataset.worker import WorkerProcess
from scenegen.dataset.plan import Resources
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError


class _Renderer:
    """The body of an actor: the same worker process as the local pool's, on whichever node Ray chose."""

    def __init__(self, root: str, tasks_per_process: int):
        self.worker = WorkerProcess(Path(root), tasks_per_process)

    def render(self, task: dict, log_path: str, result_path: str) -> dict:
        return self.worker.run(Task.from_json(task), Path(log_path), Path(result_path))

    def close(self) -> None:
        self.worker.close()


class RayPool:
    """Keeps every actor busy with one task; slots = the number of actors."""

    def __init__(self, root: Path, address: str, resources: Resources, tasks_per_process: int = 1):
        try:
            import ray
        except ModuleNotFoundError:
            raise UserError("--ray needs the Python package ray, which is not installed; "
                            "run the README's set-up (pip install 'scenegen[cluster]')") from None
        self._ray = ray
        self._idle, self._busy = [], {}          # idle actors; object ref -> the actor rendering it
        self._owns = not ray.is_initialized()      # a caller that connected to Ray itself keeps its connection
        try:
            if self._owns:
                ray.init(address=address, include_dashboard=False, logging_level=logging.WARNING,
                         log_to_driver=False)
        except ConnectionError as exc:
            raise UserError(f"no Ray cluster found at --ray {address} ({exc}); start one with `ray start --head`, "
                            f"or use --ray local to start Ray inside this command") from None
        memory = int(resources.memory_gb * 2**30)
        nodes = [n.get("Resources", {}) for n in ray.nodes() if n.get("Alive")]
        if not any(r.get("CPU", 0.0) >= resources.cpus and r.get("memory", 0.0) >= memory for r in nodes):
            self.close()
            raise UserError(f"no node of the Ray cluster at --ray {address} has {resources.cpus:g} CPUs and "
                            f"{resources.memory_gb:g} GiB for one task; lower [resources] in the plan or add nodes")
        self.root = root
        self.slots = self.parallel_tasks(resources.cpus)
        cpus = ray.cluster_resources().get("CPU", 0.0)
        self.where = (f"Ray ({address}, {cpus:g} CPUs, {self.slots} worker{'s' if self.slots != 1 else ''} of "
                      f"{resources.cpus:g} CPU and {resources.memory_gb:g} GiB)")
        actor = ray.remote(num_cpus=resources.cpus, memory=memory, max_restarts=0)(_Renderer)
        self._new_actor = lambda: actor.remote(str(root), tasks_per_process)
        self._idle = [self._new_actor() for _ in range(self.slots)]

    def parallel_tasks(self, cpus_per_task: float) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1.0) // cpus_per_task))

    def submit(self, task: Task, log_path: Path, result_path: Path):
        actor = self._idle.pop()       # build.py never submits more tasks than there are slots
        ref = actor.render.remote(task.to_json(), str(log_path), str(result_path))
        self._busy[ref] = actor
        return ref

    def wait(self, handles: list, timeout: float) -> list[tuple[object, dict]]:
        ready, _ = self._ray.wait(handles, num_returns=1, timeout=timeout)
        if ready:
            ready, _ = self._ray.wait(handles, num_returns=len(handles), timeout=0)
        out = []
        for ref in ready:
            actor = self._busy.pop(ref)
            try:
                out.append((ref, self._ray.get(ref)))
            except self._ray.exceptions.RayError as exc:     # the node or the actor died: a new actor takes its place
                out.append((ref, {"ok": False, "error": f"the Ray task failed ({str(exc).splitlines()[0]})"}))
                self._ray.kill(actor)
                actor = self._new_actor()
            self._idle.append(actor)
        return out

    def close(self) -> None:
        actors = self._idle + list(self._busy.values())
        try:
            self._ray.get([a.close.remote() for a in actors])
        except self._ray.exceptions.RayError:      # an actor already gone has no worker left to stop
            pass
        if self._owns:
            self._ray.shutdown()
