"""The renderer-agnostic scene description (SceneSpec): meshes, materials, sun, sky, weather, a hash.

Everything an engine needs to render a world lives here as plain numpy and dataclasses. A SceneSpec is
written as ``scene.json`` (everything but the arrays) and ``meshes.npz`` (the arrays) and read back
bit for bit; its content hash covers both, so the same seed and settings give the same hash.

Conventions: world frame right-handed, Z up, metres; colours are linear RGB in [0, 1].

Large-scale variation (a field drier in one corner, a worn edge along a track) is a second material
blended in per vertex: a Material may name a ``blend_with`` partner and a MeshObject may carry
``weights`` (one per vertex, 0 = its own material, 1 = the partner), interpolated across each face.
Both engines mix the two BSDFs by that weight (Cycles: Mix Shader on a point attribute; Mitsuba:
blendbsdf on a mesh attribute), so the variation needs no texture larger than one tile.

A MeshObject may also carry shading ``normals`` (one unit vector per vertex): rounded things built of
flat facets (leaf clusters, bushes) are then shaded smooth by both engines; the geometry, and so the
depth, stays the facets'.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from scenegen.atomic import atomic_write_bytes

SPEC_VERSION = 2

MATERIAL_PATTERNS = (
    "solid",      # base colour with gentle noise
    "noise",      # fractal noise mixing base and secondary colour
    "stripes",    # parallel rows (crop rows, ploughed soil), along texture u
    "bricks",     # running-bond bricks, mortar in secondary colour
    "tiles",      # square tiles / paving / roof tiles
    "windows",    # facade: window grid (secondary colour) on a wall (base colour)
    "asphalt",    # dark grainy noise with optional lane markings in params
    "foliage",    # clumpy leaf noise
    "water",      # smooth, low roughness
    "mown",       # lawn: sharp-edged light/dark mowing bands along u, clumpy grass
)


@dataclass(frozen=True)
class Material:
    """A procedural material with the same description for every engine.

    Engines never interpret ``pattern`` themselves: they use the texture baked from this description
    by :func:`scenegen.textures.bake_texture` and map it with the mesh UVs, which are in units of
    texture tiles (one tile spans ``tile_m`` metres on the surface).
    """

    name: str
    pattern: str
    base_color: tuple[float, float, float]
    secondary_color: tuple[float, float, float] = (0.0, 0.0, 0.0)
    tile_m: float = 4.0
    roughness: float = 0.8
    metallic: float = 0.0
    # Pattern parameters (row count per tile, brick rows, window columns, contrast, ...): flat floats.
    params: dict[str, float] = field(default_factory=dict)
    seed: int = 0
    blend_with: str = ""           # a second material, mixed in by the objects' vertex weights (module docstring)

    def __post_init__(self):
        if self.pattern not in MATERIAL_PATTERNS:
            raise ValueError(f"unknown material pattern {self.pattern!r}; expected one of {MATERIAL_PATTERNS}")
        if self.blend_with == self.name:
            raise ValueError(f"material {self.name!r} cannot blend with itself")


# The types a MeshObject stores its arrays in (vertices stay float64).
MESH_STORED_TYPES = {"uvs": np.float32, "weights": np.float32, "normals": np.float32, "faces": np.int32}


@dataclass
class MeshObject:
    """One mesh with one material.

    vertices: (N, 3) float64 world coordinates in metres.
    faces: (M, 3) int32 vertex indices, counter-clockwise seen from outside.
    uvs: (N, 2) float32 texture coordinates in tiles (vertices are duplicated where UVs are discontinuous),
    or with ``uv_faces`` any number of them, indexed per face corner.
    weights: (N,) float32 in [0, 1] or None: per vertex, the share of the material's ``blend_with``
    partner (None = 0 everywhere).
    normals: (N, 3) float32 unit shading normals or None (the engines' own: flat or smoothed by angle).
    uv_faces: (M, 3) int32 or None: a faceted mesh, whose faces share vertex positions but each has UVs of its
    own (projected on its plane): uv_faces[i, k] is the UV of face i's corner k. Such a mesh is shaded flat
    where it has no normals, and ``unshared()`` is the same surface with per-vertex UVs, for engines and
    formats that keep UVs per vertex. (Leaf clusters: their vertices shared, a world's meshes half the size.)
    """

    name: str
    category: str
    material: str
    vertices: np.ndarray
    faces: np.ndarray
    uvs: np.ndarray
    weights: np.ndarray | None = None
    normals: np.ndarray | None = None
    uv_faces: np.ndarray | None = None

    def __post_init__(self):
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64).reshape(-1, 3)
        self.faces = np.ascontiguousarray(self.faces, dtype=MESH_STORED_TYPES["faces"]).reshape(-1, 3)
        self.uvs = np.ascontiguousarray(self.uvs, dtype=MESH_STORED_TYPES["uvs"]).reshape(-1, 2)
        if self.uv_faces is None:
            if len(self.uvs) != len(self.vertices):
                raise ValueError(f"mesh {self.name!r}: {len(self.uvs)} UVs for {len(self.vertices)} vertices")
        else:
            self.uv_faces = np.ascontiguousarray(self.uv_faces, dtype=MESH_STORED_TYPES["faces"]).reshape(-1, 3)
            if len(self.uv_faces) != len(self.faces):
                raise ValueError(f"mesh {self.name!r}: {len(self.uv_faces)} UV faces for {len(self.faces)} faces")
            if len(self.uv_faces) and (self.uv_faces.min() < 0 or self.uv_faces.max() >= len(self.uvs)):
                raise ValueError(f"mesh {self.name!r}: UV face index out of range")
        if self.weights is not None:
            self.weights = np.ascontiguousarray(self.weights, dtype=MESH_STORED_TYPES["weights"]).reshape(-1)
            if len(self.weights) != len(self.vertices):
                raise ValueError(f"mesh {self.name!r}: {len(self.weights)} weights for {len(self.vertices)} vertices")
            if not np.all((self.weights >= 0.0) & (self.weights <= 1.0)):
                raise ValueError(f"mesh {self.name!r}: blend weights must lie in [0, 1]")
        if self.normals is not None:
            self.normals = np.ascontiguousarray(self.normals, dtype=MESH_STORED_TYPES["normals"]).reshape(-1, 3)
            if len(self.normals) != len(self.vertices):
                raise ValueError(f"mesh {self.name!r}: {len(self.normals)} normals for {len(self.vertices)} vertices")
            lengths = np.sqrt(np.einsum("ij,ij->i", self.normals, self.normals))    # no (N, 3) temporary
            if not np.allclose(lengths, 1.0, atol=1e-3):
                raise ValueError(f"mesh {self.name!r}: shading normals must be unit vectors")
        if len(self.faces) and (self.faces.min() < 0 or self.faces.max() >= len(self.vertices)):
            raise ValueError(f"mesh {self.name!r}: face index out of range")

    def corner_uvs(self) -> np.ndarray:
        """Each face corner's UV: (M, 3, 2) float32."""
        return self.uvs[self.faces if self.uv_faces is None else self.uv_faces]

    def unshared(self) -> "MeshObject":
        """The same mesh with UVs per vertex: itself, or for a faceted mesh (``uv_faces``) every face corner a
        vertex of its own (positions, weights and normals taken from the shared vertices, UVs from uv_faces),
        in corner order."""
        if self.uv_faces is None:
            return self
        faces, uvs, (vertices, weights, normals) = unshare_corners(self.faces, self.uv_faces, self.uvs,
                                                                   (self.vertices, self.weights, self.normals))
        return MeshObject(self.name, self.category, self.material, vertices, faces, uvs, weights, normals)


def has_vertex_per_corner(vertex_count: int, faces: np.ndarray) -> bool:
    """True for a mesh whose vertices are its face corners in order (faces = 0 .. 3M - 1): a faceted mesh, each vertex
    in one face (what unshare_corners makes)."""
    return vertex_count == faces.size and np.array_equal(faces.ravel(), np.arange(faces.size))


def unshare_corners(faces: np.ndarray, uv_faces: np.ndarray, uvs: np.ndarray, per_vertex: tuple):
    """A mesh with UVs per face corner as one with a vertex per corner: (faces (M, 3) int64 = 0 .. 3M - 1 in
    corner order, uvs (3M, 2), the per-vertex arrays of per_vertex (None stays None) taken at each corner)."""
    corners = faces.ravel()          # np.take: several times faster than indexing with an array
    return (np.arange(len(corners), dtype=np.int64).reshape(-1, 3), np.take(uvs, uv_faces.ravel(), axis=0),
            tuple(None if a is None else np.take(a, corners, axis=0) for a in per_vertex))


@dataclass(frozen=True)
class Sun:
    """A distant light. Azimuth is clockwise from north (+Y) towards east (+X); elevation above the horizon."""

    azimuth_deg: float = 135.0
    elevation_deg: float = 45.0
    strength: float = 4.0          # irradiance, W/m² in Blender's sun units
    color: tuple[float, float, float] = (1.0, 0.96, 0.9)
    angle_deg: float = 0.53        # angular diameter: soft shadows

    def direction(self) -> np.ndarray:
        """Unit vector from the scene towards the sun, world frame, shape (3,)."""
        az, el = np.radians(self.azimuth_deg), np.radians(self.elevation_deg)
        return np.array([np.sin(az) * np.cos(el), np.cos(az) * np.cos(el), np.sin(el)])


@dataclass(frozen=True)
class Sky:
    """Sky model: 'clear' (physical sky from the sun position) or 'overcast' (uniform grey dome)."""

    kind: str = "clear"
    strength: float = 1.0
    turbidity: float = 2.5
    overcast_color: tuple[float, float, float] = (0.6, 0.62, 0.65)


@dataclass(frozen=True)
class Weather:
    """Haze, mist and the rain look; applied in the same way by every engine.

    Haze follows Koschmieder's law: a surface at distance d keeps exp(-d / haze_distance_m) of its own
    radiance and takes the rest from ``haze_color``. ``haze_distance_m = 0`` means no haze.
    """

    haze_distance_m: float = 0.0
    haze_color: tuple[float, float, float] = (0.7, 0.75, 0.8)
    rain: bool = False
    wetness: float = 0.0           # 0 dry .. 1 soaked: darker, glossier roads and roofs


@dataclass
class HeightGrid:
    """Highest surface point (terrain and everything standing on it) per cell, for clearance checks.

    heights: (rows, cols) float32; cell (r, c) covers x in [x0 + c*cell, x0 + (c+1)*cell), same for y with y0.
    """

    x0: float
    y0: float
    cell_m: float
    heights: np.ndarray

    def max_height_near(self, xy: np.ndarray, radius_m: float) -> np.ndarray:
        """Highest surface within a square of half-size radius_m around each point. xy: (N, 2) -> (N,)."""
        xy = np.atleast_2d(np.asarray(xy, dtype=np.float64))
        rows, cols = self.heights.shape
        r = int(np.ceil(radius_m / self.cell_m))
        ci = np.floor((xy[:, 0] - self.x0) / self.cell_m).astype(int)
        ri = np.floor((xy[:, 1] - self.y0) / self.cell_m).astype(int)
        out = np.empty(len(xy))
        for k, (rr, cc) in enumerate(zip(ri, ci)):
            window = self.heights[max(rr - r, 0):min(rr + r + 1, rows), max(cc - r, 0):min(cc + r + 1, cols)]
            # Outside the grid there is nothing to hit but the sampled border is the best guess we have.
            out[k] = window.max() if window.size else self.heights.max()
        return out


@dataclass
class SceneSpec:
    """A complete world: what to render, and what the trajectory planner needs to fly it safely.

    extent: (xmin, ymin, xmax, ymax) of the generated world in metres.
    poi: (3,) point of interest (orbits look at it), on the ground at an object; poi_kind names what
    stands there ('farmstead', 'building', 'landmark', 'tree_group', ...).
    flight_paths: polylines (K, 2) along streets or tracks, for forward flights.
    """

    kind: str
    seed: int
    extent: tuple[float, float, float, float]
    poi: tuple[float, float, float]
    objects: list[MeshObject]
    materials: dict[str, Material]
    sun: Sun
    sky: Sky
    weather: Weather
    heights: HeightGrid
    flight_paths: list[np.ndarray] = field(default_factory=list)
    settings: dict = field(default_factory=dict)   # the generator's resolved settings, for the record
    poi_kind: str = "point"

    # ---------------------------------------------------------------- content hash

    def content_hash(self) -> str:
        """sha256 over the JSON description and every array's bytes, in a fixed order."""
        h = hashlib.sha256()
        h.update(json.dumps(self._header(), sort_keys=True).encode())
        for name, arr in sorted(self._arrays().items()):
            h.update(name.encode())
            h.update(str(arr.dtype).encode() + str(arr.shape).encode())
            h.update(np.ascontiguousarray(arr).tobytes())
        return h.hexdigest()

    # ---------------------------------------------------------------- geometry helpers

    def triangle_count(self) -> int:
        return int(sum(len(o.faces) for o in self.objects))

    def to_trimesh_scene(self):
        """The world as a trimesh.Scene with one geometry per object (world frame, metres)."""
        import trimesh

        scene = trimesh.Scene()
        for obj in self.objects:
            mesh = trimesh.Trimesh(obj.vertices, obj.faces, process=False)
            scene.add_geometry(mesh, node_name=obj.name, geom_name=obj.name)
        return scene

    def merged_mesh(self):
        """All objects as one trimesh.Trimesh (for ray casting), vertices exactly as stored."""
        import trimesh

        offsets = np.cumsum([0] + [len(o.vertices) for o in self.objects[:-1]])
        vertices = np.concatenate([o.vertices for o in self.objects])
        faces = np.concatenate([o.faces + off for o, off in zip(self.objects, offsets)])
        return trimesh.Trimesh(vertices, faces, process=False)

    # ---------------------------------------------------------------- serialisation

    def _header(self) -> dict:
        return {
            "spec_version": SPEC_VERSION,
            "kind": self.kind,
            "seed": int(self.seed),
            "extent": [float(v) for v in self.extent],
            "poi": [float(v) for v in self.poi],
            "poi_kind": self.poi_kind,
            "materials": {k: _material_to_json(m) for k, m in sorted(self.materials.items())},
            "objects": [{"name": o.name, "category": o.category, "material": o.material,
                         "weights": o.weights is not None, "normals": o.normals is not None}
                        | ({"uv_faces": True} if o.uv_faces is not None else {}) for o in self.objects],
            "sun": dataclasses.asdict(self.sun),
            "sky": dataclasses.asdict(self.sky),
            "weather": dataclasses.asdict(self.weather),
            "heights": {"x0": self.heights.x0, "y0": self.heights.y0, "cell_m": self.heights.cell_m},
            "n_flight_paths": len(self.flight_paths),
            "settings": self.settings,
        }

    def _arrays(self) -> dict[str, np.ndarray]:
        arrays = {"heights": np.asarray(self.heights.heights, dtype=np.float32)}
        for i, o in enumerate(self.objects):
            arrays[f"obj{i:05d}_vertices"] = o.vertices
            arrays[f"obj{i:05d}_faces"] = o.faces
            arrays[f"obj{i:05d}_uvs"] = o.uvs
            if o.weights is not None:
                arrays[f"obj{i:05d}_weights"] = o.weights
            if o.normals is not None:
                arrays[f"obj{i:05d}_normals"] = o.normals
            if o.uv_faces is not None:
                arrays[f"obj{i:05d}_uvfaces"] = o.uv_faces
        for i, p in enumerate(self.flight_paths):
            arrays[f"path{i:04d}"] = np.asarray(p, dtype=np.float64)
        return arrays

    def save(self, folder: str | Path) -> str:
        """Write scene.json + meshes.npz into folder; returns the content hash."""
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        digest = self.content_hash()
        header = self._header() | {"hash": digest}
        atomic_write_bytes(folder / "scene.json", json.dumps(header, indent=1, sort_keys=True).encode())
        import io

        buf = io.BytesIO()
        np.savez_compressed(buf, **self._arrays())
        atomic_write_bytes(folder / "meshes.npz", buf.getvalue())
        return digest

    @classmethod
    def load(cls, folder: str | Path) -> "SceneSpec":
        folder = Path(folder)
        header = json.loads((folder / "scene.json").read_text())
        with np.load(folder / "meshes.npz") as npz:
            arrays = {k: npz[k] for k in npz.files}
        objects = [
            MeshObject(o["name"], o["category"], o["material"], arrays[f"obj{i:05d}_vertices"],
                       arrays[f"obj{i:05d}_faces"], arrays[f"obj{i:05d}_uvs"], arrays.get(f"obj{i:05d}_weights"),
                       arrays.get(f"obj{i:05d}_normals"), arrays.get(f"obj{i:05d}_uvfaces"))
            for i, o in enumerate(header["objects"])
        ]
        h = header["heights"]
        spec = cls(
            kind=header["kind"],
            seed=header["seed"],
            extent=tuple(header["extent"]),
            poi=tuple(header["poi"]),
            objects=objects,
            materials={k: _material_from_json(v) for k, v in header["materials"].items()},
            sun=Sun(**_tuples(header["sun"])),
            sky=Sky(**_tuples(header["sky"])),
            weather=Weather(**_tuples(header["weather"])),
            heights=HeightGrid(h["x0"], h["y0"], h["cell_m"], arrays["heights"]),
            flight_paths=[arrays[f"path{i:04d}"] for i in range(header["n_flight_paths"])],
            settings=header["settings"],
            poi_kind=header.get("poi_kind", "point"),
        )
        return spec


def _tuples(d: dict) -> dict:
    """JSON turns tuples into lists; dataclass fields that are colours want tuples back."""
    return {k: tuple(v) if isinstance(v, list) else v for k, v in d.items()}


def _material_to_json(m: Material) -> dict:
    return dataclasses.asdict(m)


def _material_from_json(d: dict) -> Material:
    return Material(**_tuples(d))
