"""The gmsh session and the readers and writers every recipe shares.

A session leaves the process's signal handlers as it found them and runs gmsh on one thread
(reproducible meshes); a mesh is written with its physical groups only, in MSH 4.1, and
checked complete (gmsh does not report a failed write); a reader takes a physical group's
elements by name as indices into the sorted node tags.
"""

from __future__ import annotations

import contextlib
import errno
import os
import signal
import threading
from pathlib import Path

import numpy as np

from .. import files


class MeshError(RuntimeError):
    """gmsh could not build or read a mesh."""


@contextlib.contextmanager
def session():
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


MSH_END = b"$EndElements\n"   # the last section of the MSH 4.1 files `write_msh` writes


def check_complete(path: Path) -> None:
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


def with_image(points: np.ndarray, plane: np.ndarray, axis: int) -> tuple[np.ndarray, np.ndarray]:
    """A half mesh's points and their mirror images about the plane coordinate[axis] = const on
    which the points `plane` lie (gmsh puts them all on it exactly; their mean is taken): the
    images after the half's points, those on the plane shared. Returns (points, image), image[i]
    the index of point i's image."""
    on = np.unique(plane)
    c = float(np.mean(points[on, axis]))
    points = points.copy()
    points[on, axis] = c
    image = np.arange(len(points))
    off = np.setdiff1d(np.arange(len(points)), on)
    image[off] = len(points) + np.arange(len(off))
    mirrored = points[off].copy()
    mirrored[:, axis] = 2 * c - mirrored[:, axis]
    return np.vstack([points, mirrored]), image
