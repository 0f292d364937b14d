"""Assembler: collects mesh parts under (category, material) keys and turns them into MeshObjects."""

from __future__ import annotations

import numpy as np

from scenegen.spec import MeshObject
from scenegen.worlds.parts import Part, concat_parts


class Assembler:
    """Parts with the same key are merged into one MeshObject (fewer objects: faster engine sync)."""

    def __init__(self):
        self._groups: dict[str, tuple[str, str, list[Part]]] = {}

    def add(self, category: str, material: str, part: Part, name: str | None = None) -> None:
        """Add a part; ``name`` keeps it a separate object (e.g. a field), otherwise it merges by material."""
        if len(part.faces) == 0:
            return
        key = name or f"{category}_{material}"
        if key not in self._groups:
            self._groups[key] = (category, material, [])
        group = self._groups[key]
        if group[:2] != (category, material):
            raise ValueError(f"object {key!r} mixes materials {group[1]!r} and {material!r}")
        group[2].append(part)

    def objects(self) -> list[MeshObject]:
        """One MeshObject per key, in the order the keys were first added. The assembler hands its parts over
        and is empty afterwards: each group's parts are let go once merged, so that a large world's parts do
        not stay in memory beside their merged copies."""
        out = []
        groups, self._groups = self._groups, {}
        for key, (category, material, parts) in groups.items():
            part = concat_parts(parts, stored=True)
            parts.clear()
            if not np.all(np.isfinite(part.vertices)) or not np.all(np.isfinite(part.uvs)):
                raise ValueError(f"object {key!r} has non-finite coordinates")
            out.append(MeshObject(key, category, material, part.vertices, part.faces, part.uvs, part.weights,
                                  part.normals, part.uv_faces))
        return out
