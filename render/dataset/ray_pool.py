"""The Ray executor: every task a Ray remote task with its resources declared, rendering in a fresh process.

``--ray local`` starts a Ray instance inside the command; ``--ray auto`` joins the cluster this machine
belongs to (``ray start``); any other value is a cluster address. The dataset folder must be on a file
system that every node sees at the same path, and every node must have the project installed.
"""

from __future__ import annotations

import logging
from pathlib import Path

from render.dataset.worker import launch
from scenegen.dataset.plan import Resources
from scenegen.dataset.tasks import Task
from scenegen.errors import UserError


def _run_on_node(root: str, task: dict, log_path: str, result_path: str) -> dict:
    """The body of the remote task: the same fresh worker process as the local pool's."""
    return launch(Path(root), Task.from_json(task), Path(log_path), Path(result_path))


class RayPool:
    """Submits every task at once; Ray runs as many as the cluster's resources allow."""

    def __init__(self, root: Path, address: str, resources: Resources):
        try:
            import ray
        except ModuleNotFoundError:
            raise UserError("--ray needs the Python package ray, which is not installed; "
                            "run the README's set-up (pip install 'scenegen[cluster]')") from None
        self._ray = ray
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
        self.slots = None
        cpus = ray.cluster_resources().get("CPU", 0.0)
        self.where = f"Ray ({address}, {cpus:g} CPUs, {resources.cpus:g} CPU and {resources.memory_gb:g} GiB per task)"
        self._remote = ray.remote(num_cpus=resources.cpus, memory=memory, max_retries=0)(_run_on_node)

    def parallel_tasks(self, cpus_per_task: float) -> int:
        return max(1, int(self._ray.cluster_resources().get("CPU", 1.0) // cpus_per_task))

    def submit(self, task: Task, log_path: Path, result_path: Path):
        return self._remote.remote(str(self.root), task.to_json(), str(log_path), str(result_path))

    def wait(self, handles: list, timeout: float) -> list[tuple[object, dict]]:
        ready, _ = self._ray.wait(handles, num_returns=1, timeout=timeout)
        if ready:
            ready, _ = self._ray.wait(handles, num_returns=len(handles), timeout=0)
        out = []
        for ref in ready:
            try:
                out.append((ref, self._ray.get(ref)))
            except self._ray.exceptions.RayError as exc:     # the node or its worker died
                out.append((ref, {"ok": False, "error": f"the Ray task failed ({str(exc).splitlines()[0]})"}))
        return out

    def close(self) -> None:
        if self._owns:
            self._ray.shutdown()
