"""Pool-and-fin geometry and its triangle mesh, built with the gmsh Python API (OCC kernel).

The pool rectangle [0, L] x [0, H] is fragmented with one rectangle per ply, which gives one
conforming mesh of the water and the plies. Physical groups: `ply1` .. `plyN` and `water`
(surfaces); `clamp` (the root edge), `wetted` (every fin edge touching water, root edge
included) and `top`, `bottom`, `left`, `right` (pool sides). Element size is `fin_size` in the
fin and grows linearly to `far_size` over the distance `grading` from the fin outline.

The mesh is linear (3-node triangles); the P2 displacement nodes are added in `fem.elements`.
A built mesh is written to `<mesh_dir>/<name>.msh` beside a key file and read back, not rebuilt,
while the geometry and the sizes stay the same.
"""

from __future__ import annotations

import contextlib
import errno
import hashlib
import json
import os
import signal
import threading
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import files
from .config import Case

MESH_FORMAT = 1  # bump when the way meshes are built changes
SIDES = ("top", "bottom", "left", "right")


class MeshError(RuntimeError):
    """gmsh could not build or read a mesh."""


@dataclass
class Mesh:
    """A conforming linear triangle mesh of the pool and the ply stack.

    points:    (n, 2) coordinates [m]
    triangles: (m, 3) vertex indices, counter-clockwise
    region:    (m,) 0 for water, i for ply i (1-based, bottom ply first)
    edges:     name -> (k, 2) vertex index pairs of the boundary group of that name
    """

    points: np.ndarray
    triangles: np.ndarray
    region: np.ndarray
    edges: dict[str, np.ndarray]

    @property
    def n_plies(self) -> int:
        return int(self.region.max())

    def summary(self) -> dict:
        """Counts per group and the smallest element, for `fin mesh`."""
        p, t = self.points, self.triangles
        e = np.concatenate([np.linalg.norm(p[t[:, i]] - p[t[:, (i + 1) % 3]], axis=1) for i in range(3)])
        groups = {"water": int(np.sum(self.region == 0))}
        for i in range(1, self.n_plies + 1):
            groups[f"ply{i}"] = int(np.sum(self.region == i))
        return {
            "nodes": len(p),
            "triangles": len(t),
            "groups": groups,
            "edges": {k: len(v) for k, v in self.edges.items()},
            "smallest_edge": float(e.min()),
            "largest_edge": float(e.max()),
        }


def mesh_key(case: Case, part: str = "fin") -> str:
    """A digest of everything the mesh depends on (a 3D case has two: the plate's, part
    "fin", and the pool's, part "pool")."""
    import gmsh

    if case.model == "3d":
        if part == "pool":
            from .plate.pool import key_data
        else:
            from .plate.mesh import key_data

        data = {**key_data(case), "gmsh": gmsh.__version__}
        return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]
    f = case.fin
    data = {
        "format": MESH_FORMAT,
        "gmsh": gmsh.__version__,
        "pool": [case.pool.length, case.pool.depth],
        "root": list(f.root),
        "plies": [[p.length, p.thickness] for p in f.layers],
        "sizes": [case.mesh.fin_size, case.mesh.far_size, case.mesh.grading],
    }
    return hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:16]


def get_mesh(case: Case, mesh_dir: str | Path = "meshes", progress=None, part: str = "fin") -> tuple[Mesh, bool]:
    """The case's mesh, read from `mesh_dir` when its key matches, else built and stored.

    Returns (mesh, reused). Processes that want the same mesh name at once (the workers of a
    study) take turns (`_lock`): each finds either no mesh or a complete one with its key.
    """
    mesh_dir = Path(mesh_dir)
    stem = case.name if part == "fin" else f"{case.name}.{part}"
    path = mesh_dir / f"{stem}.msh"
    keyfile = mesh_dir / f"{stem}.key"
    key = mesh_key(case, part)
    with _lock(mesh_dir, stem):
        if path.exists() and keyfile.exists() and keyfile.read_text().strip() == key:
            try:
                return read_msh(path, case.model, part), True
            except MeshError:
                pass  # unreadable: rebuild below
        files.check_writable(mesh_dir, directory=True)
        with files.atomic(path) as tmp:
            _build(case, tmp, part)
            _check_complete(tmp)
            mesh = read_msh(tmp, case.model, part)
        files.write_bytes(keyfile, (key + "\n").encode())
    return mesh, False


@contextlib.contextmanager
def _lock(mesh_dir: Path, name: str):
    """An exclusive lock on a mesh name across processes (flock on `.<name>.lock`); none where
    the folder cannot hold the lock file (a read-only cache: nobody builds there)."""
    try:
        import fcntl
        mesh_dir.mkdir(parents=True, exist_ok=True)
        fh = open(mesh_dir / f".{name}.lock", "a")
    except (ImportError, OSError):
        yield
        return
    with fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        yield


MSH_END = b"$EndElements\n"   # the last section of the MSH 4.1 files `_build` writes


def _check_complete(path: Path) -> None:
    """gmsh does not report a failed write (a full disk leaves a truncated file): an OSError
    when the file does not end with its last section."""
    with open(path, "rb") as fh:
        fh.seek(0, os.SEEK_END)
        fh.seek(max(0, fh.tell() - len(MSH_END)))
        if fh.read() == MSH_END:
            return
    free = files.free_bytes(path)
    if free is not None and free < 1 << 20:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    raise OSError(errno.EIO, "gmsh wrote the mesh file incompletely", str(path))


def build_mesh(case: Case, part: str = "fin") -> Mesh:
    """Build the mesh without touching the mesh cache (tests, benchmarks)."""
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "mesh.msh"
        _build(case, p, part)
        return read_msh(p, case.model, part)


@contextlib.contextmanager
def _gmsh_session():
    """An initialised gmsh that leaves the process's signal handlers as it found them.

    gmsh installs handlers of its own (SIGTERM back to the default, for one), which would
    turn a clean SIGTERM exit into a kill; interruptible=False keeps Python's SIGINT.
    """
    import gmsh

    # Off the main thread (a Dask worker's task) Python cannot set signal handlers, and gmsh,
    # initialised not interruptible, installs none there that need undoing.
    main = threading.current_thread() is threading.main_thread()
    saved = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)} if main else {}
    gmsh.initialize(readConfigFiles=False, interruptible=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.option.setNumber("General.NumThreads", 1)
        yield gmsh
    finally:
        gmsh.finalize()
        for sig, handler in saved.items():
            if handler is not None:
                signal.signal(sig, handler)


def _build(case: Case, path: Path, part: str = "fin") -> None:
    if case.model == "3d" and part == "pool":
        from .plate.pool import build_model
    elif case.model == "3d":
        from .plate.mesh import build_model
    else:
        build_model = _build_model
    with _gmsh_session() as gmsh:
        try:
            build_model(gmsh, case, path)
        except Exception as exc:  # gmsh raises bare Exceptions with its last error
            raise MeshError(f"gmsh could not mesh the case: {exc}") from None


def _build_model(gmsh, case: Case, path: Path) -> None:
    gmsh.model.add(case.name)
    occ = gmsh.model.occ
    L, H = case.pool.length, case.pool.depth
    x0, y0 = case.fin.root
    pool = occ.addRectangle(0, 0, 0, L, H)
    plies, y = [], y0
    for p in case.fin.layers:
        plies.append(occ.addRectangle(x0, y, 0, p.length, p.thickness))
        y += p.thickness
    _, outmap = occ.fragment([(2, pool)], [(2, s) for s in plies])
    occ.synchronize()
    ply_surfs = [[t for d, t in outmap[1 + i] if d == 2] for i in range(len(plies))]
    fin_set = {t for s in ply_surfs for t in s}
    water = [t for d, t in gmsh.model.getEntities(2) if t not in fin_set]

    def boundary(surfs):
        return {abs(t) for d, t in gmsh.model.getBoundary([(2, s) for s in surfs], combined=False,
                                                              oriented=False)}

    fin_curves, water_curves = boundary(fin_set), boundary(water)
    wetted = sorted(fin_curves & water_curves)
    tol = 1e-6 * max(L, H)  # OCC pads bounding boxes by its tolerance
    clamp, sides = [], {s: [] for s in SIDES}
    for c in sorted(fin_curves | water_curves):
        xmin, ymin, _, xmax, ymax, _ = gmsh.model.getBoundingBox(1, c)
        if c in fin_curves and abs(xmin - x0) < tol and abs(xmax - x0) < tol:
            clamp.append(c)
        if abs(ymax) < tol:
            sides["bottom"].append(c)
        elif abs(ymin - H) < tol:
            sides["top"].append(c)
        elif abs(xmax) < tol:
            sides["left"].append(c)
        elif abs(xmin - L) < tol:
            sides["right"].append(c)

    for i, s in enumerate(ply_surfs):
        gmsh.model.addPhysicalGroup(2, s, name=f"ply{i + 1}")
    gmsh.model.addPhysicalGroup(2, water, name="water")
    gmsh.model.addPhysicalGroup(1, clamp, name="clamp")
    gmsh.model.addPhysicalGroup(1, wetted, name="wetted")
    for s in SIDES:
        gmsh.model.addPhysicalGroup(1, sides[s], name=s)

    # Size: fin_size inside the fin, then linear growth to far_size over `grading`.
    ms = case.mesh
    fld = gmsh.model.mesh.field
    dist = fld.add("Distance")
    fld.setNumbers(dist, "CurvesList", wetted)
    fld.setNumber(dist, "Sampling", int(min(20000, max(20, 2 * case.fin.length / ms.fin_size))))
    thr = fld.add("Threshold")
    fld.setNumber(thr, "InField", dist)
    fld.setNumber(thr, "SizeMin", ms.fin_size)
    fld.setNumber(thr, "SizeMax", ms.far_size)
    fld.setNumber(thr, "DistMin", 0.0)
    fld.setNumber(thr, "DistMax", ms.grading)
    const = fld.add("Constant")
    fld.setNumber(const, "VIn", ms.fin_size)
    fld.setNumber(const, "VOut", ms.far_size)
    fld.setNumbers(const, "SurfacesList", sorted(fin_set))
    fld.setNumber(const, "IncludeBoundary", 1)
    mn = fld.add("Min")
    fld.setNumbers(mn, "FieldsList", [thr, const])
    fld.setAsBackgroundMesh(mn)
    sizes_from_fields_only(gmsh)
    gmsh.option.setNumber("Mesh.Algorithm", 6)
    gmsh.option.setNumber("Mesh.RandomSeed", 1)
    gmsh.model.mesh.generate(2)
    write_msh(gmsh, path)


def read_msh(path: str | Path, model: str = "2d", part: str = "fin"):
    """Read a mesh written by `_build` (physical groups by name): a `Mesh`, or for a 3D case a
    `plate.mesh.PlateMesh` (part "fin") or a `plate.pool.PoolMesh` (part "pool")."""
    if model == "3d" and part == "pool":
        from .plate.pool import read_model
    elif model == "3d":
        from .plate.mesh import read_model
    else:
        read_model = _read_model
    with _gmsh_session() as gmsh:
        try:
            return read_model(gmsh, path)
        except MeshError:
            raise
        except Exception as exc:
            raise MeshError(f"cannot read mesh {path}: {exc}") from None


def sorted_nodes(gmsh, dim: int = 2) -> tuple[np.ndarray, np.ndarray]:
    """The open model's node tags, ascending, and their first `dim` coordinates."""
    tags, xyz, _ = gmsh.model.mesh.getNodes()
    order = np.argsort(tags)
    return tags[order], xyz.reshape(-1, 3)[order, :dim].copy()


def sizes_from_fields_only(gmsh) -> None:
    """Element sizes from the background field alone, not from points, curvature or boundaries."""
    for opt in ("MeshSizeExtendFromBoundary", "MeshSizeFromPoints", "MeshSizeFromCurvature"):
        gmsh.option.setNumber(f"Mesh.{opt}", 0)


def write_msh(gmsh, path) -> None:
    """Write the physical groups' elements only, in MSH 4.1."""
    gmsh.option.setNumber("Mesh.SaveAll", 0)
    gmsh.option.setNumber("Mesh.MshFileVersion", 4.1)
    gmsh.write(str(path))


# gmsh element types: number of nodes
NODES_OF = {1: 2, 2: 3, 3: 4, 4: 4}          # line, triangle, quadrilateral, tetrahedron
ELEMENT_NAMES = {1: "line", 2: "triangle", 3: "quadrilateral", 4: "tetrahedron"}


def physical_groups(gmsh) -> dict:
    """The open model's physical groups: name -> (dim, tag)."""
    return {gmsh.model.getPhysicalName(d, t): (d, t) for d, t in gmsh.model.getPhysicalGroups()}


def group_cells(gmsh, groups: dict, name: str, etype: int, tags: np.ndarray, path) -> np.ndarray:
    """The elements of physical group `name`, (k, nodes) as indices into the sorted node `tags`;
    any element of another type than `etype` is a MeshError naming the file and the group."""
    d, g = groups[name]
    n = NODES_OF[etype]
    out = []
    for ent in gmsh.model.getEntitiesForPhysicalGroup(d, g):
        for et, en in zip(*gmsh.model.mesh.getElements(d, ent)[::2]):
            if et != etype:
                raise MeshError(f"{path}: {name} has elements of gmsh type {et}, "
                                f"not only {ELEMENT_NAMES[etype]}s")
            out.append(np.searchsorted(tags, en).reshape(-1, n))
    return np.concatenate(out).astype(np.int64) if out else np.zeros((0, n), np.int64)


def compact(points: np.ndarray, cells: np.ndarray, edges: dict) -> tuple[np.ndarray, np.ndarray, dict]:
    """Keep only the points that cells use, numbered compactly (cells and edges renumbered)."""
    used = np.unique(cells)
    remap = -np.ones(len(points), np.int64)
    remap[used] = np.arange(len(used))
    return points[used], remap[cells], {k: remap[v] for k, v in edges.items()}


def _read_model(gmsh, path) -> Mesh:
    gmsh.open(str(path))
    tags, points = sorted_nodes(gmsh)
    groups = physical_groups(gmsh)
    n_plies = sum(1 for k in groups if k.startswith("ply"))
    tris = [group_cells(gmsh, groups, name, 2, tags, path)
            for name in ["water"] + [f"ply{i}" for i in range(1, n_plies + 1)]]
    region = np.concatenate([np.full(len(t), r, np.int64) for r, t in enumerate(tris)])
    triangles = np.concatenate(tris)
    edges = {name: group_cells(gmsh, groups, name, 1, tags, path) for name in ["clamp", "wetted", *SIDES]}
    points, triangles, edges = compact(points, triangles, edges)
    # Counter-clockwise orientation.
    p = points[triangles]
    area2 = (p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1]) - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1])
    flip = area2 < 0
    triangles[flip] = triangles[flip][:, [0, 2, 1]]
    return Mesh(points, triangles, region, edges)
