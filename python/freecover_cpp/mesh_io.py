"""Mesh loading: read a triangle mesh file through trimesh, scale it to metres and check it.

Errors (``MeshError``) name the file and, where one is at fault, the face or vertex; the
checks themselves are the C++ core's ``validate_mesh``, so Python and C++ agree on what a
valid mesh is. Things that load but look wrong are ``MeshWarning`` warnings, also kept in
``Mesh.warnings``.
"""

from __future__ import annotations

import dataclasses
import pathlib
import re
import warnings as _warnings
from typing import List, Optional

import numpy as np

from . import _core

# trimesh and scipy are imported where a mesh is read or checked: `--help`, a bad job file and the
# Python API without a mesh start without them (about 1.5 s).

#: Metres per declared mesh unit.
UNIT_SCALE = {"m": 1.0, "cm": 0.01, "mm": 0.001, "in": 0.0254}
#: File extensions load_mesh reads (lower case).
SUPPORTED_EXTENSIONS = (".stl", ".obj", ".ply", ".off", ".glb")
#: A part whose bounding-box diagonal lies outside this range (metres) was likely declared in the wrong units.
PLAUSIBLE_DIAGONAL_M = (1e-3, 10.0)

_INT32_MAX = np.iinfo(np.int32).max


class MeshWarning(UserWarning):
    """A mesh that loads but looks wrong: non-manifold edges, several parts, an implausible size."""


@dataclasses.dataclass(eq=False)
class Mesh:
    """A triangle mesh in metres: ``vertices`` float64 (n, 3), ``faces`` int32 (m, 3), both C-contiguous."""

    vertices: np.ndarray
    faces: np.ndarray
    source: Optional[pathlib.Path] = None  #: the file it was read from, if any
    units: str = "m"  #: the units the file was declared in (the arrays are always metres)
    warnings: List[str] = dataclasses.field(default_factory=list)  #: MeshWarning messages raised on load

    def __post_init__(self):
        self.vertices = np.ascontiguousarray(self.vertices, dtype=np.float64)
        if self.vertices.ndim != 2 or self.vertices.shape[1] != 3:
            raise _core.InvalidInputError(f"vertices must have shape (n, 3), got {self.vertices.shape}")
        self.faces = _faces_as_int32(np.asarray(self.faces), len(self.vertices))
        if self.source is not None:
            self.source = pathlib.Path(self.source)

    def __repr__(self) -> str:
        name = f"'{self.source.name}', " if self.source is not None else ""
        noted = f", {len(self.warnings)} warning(s)" if self.warnings else ""
        return f"Mesh({name}{len(self.vertices)} vertices, {len(self.faces)} faces, units='{self.units}'{noted})"

    def transformed(self, transform) -> "Mesh":
        """This mesh with its vertices mapped by a 4x4 affine transform (metres).

        A mirroring transform (negative determinant) also reverses each face's winding, so the
        normals keep pointing to the same side of the surface.
        """
        t = np.asarray(transform, dtype=np.float64)
        if t.shape != (4, 4):
            raise _core.InvalidInputError(f"transform must be a 4x4 matrix, got shape {t.shape}")
        if not np.all(np.isfinite(t)):
            raise _core.InvalidInputError("transform has non-finite entries")
        if not np.array_equal(t[3], [0.0, 0.0, 0.0, 1.0]):
            raise _core.InvalidInputError(f"transform must be affine (last row 0 0 0 1), got last row {t[3]}")
        faces = self.faces[:, ::-1] if np.linalg.det(t[:3, :3]) < 0 else self.faces
        return Mesh(self.vertices @ t[:3, :3].T + t[:3, 3], faces, self.source, self.units, list(self.warnings))


def load_mesh(path, units: str = "m") -> Mesh:
    """Read a triangle mesh (STL, OBJ, PLY, OFF, GLB) in the declared ``units`` (m | cm | mm | in), as metres.

    A GLB scene becomes one mesh: every triangle geometry, placed by the scene graph's transforms.
    Raises ``MeshError`` naming the file (and the face or vertex at fault); warns ``MeshWarning``.
    """
    path = pathlib.Path(path)
    if units not in UNIT_SCALE:
        raise _core.InvalidInputError(f"units must be one of {', '.join(UNIT_SCALE)}; got '{units}'")
    vertices, faces = _read_triangles(path)
    vertices = vertices * UNIT_SCALE[units]
    try:
        faces = _faces_as_int32(faces, len(vertices))
        _core.validate_mesh(vertices, faces)
    except _core.MeshError as e:
        raise _core.MeshError(f"{path}: {e}") from None
    mesh = Mesh(vertices, faces, path, units)
    mesh, dropped = _drop_islands(mesh)
    for message in dropped + _doubts(mesh):
        mesh.warnings.append(message)
        _warnings.warn(f"{path}: {message}", MeshWarning, stacklevel=2)
    return mesh


def _read_triangles(path: pathlib.Path):
    """The file's vertices (float64, file units) and faces (integer), unchecked."""
    if not path.exists():
        raise _core.MeshError(f"{path}: no such file")
    if not path.is_file():
        raise _core.MeshError(f"{path}: not a file")
    extension = path.suffix.lower()
    if extension not in SUPPORTED_EXTENSIONS:
        raise _core.MeshError(
            f"{path}: unsupported format '{path.suffix}' (supported: {', '.join(SUPPORTED_EXTENSIONS)})"
        )
    import trimesh

    try:
        # process=False, validate=False: trimesh would otherwise merge vertices and drop bad faces;
        # maintain_order keeps an OBJ's own vertex numbering. Both let the checks name the face at fault.
        options = {"maintain_order": True} if extension == ".obj" else {}
        with _warnings.catch_warnings(), np.errstate(all="ignore"):
            # numpy warns while trimesh casts garbage (NaN, huge indices); the checks below report it.
            _warnings.simplefilter("ignore", RuntimeWarning)
            scene = trimesh.load_scene(str(path), file_type=extension[1:], process=False, validate=False, **options)
    except Exception as e:  # trimesh raises many types for unreadable files
        index_problem = _first_bad_index(path, extension)
        raise _core.MeshError(f"{path}: {index_problem or f'cannot be read as {extension} ({e})'}") from None
    vertices, faces = _concatenate(scene)
    if len(faces) == 0:
        raise _core.MeshError(f"{path}: mesh is empty (no triangles: the file is empty or not a valid {extension} file)")
    if extension == ".stl":
        # STL stores each triangle's corners separately; equal positions are one vertex.
        vertices, faces = _weld(vertices, faces)
    return vertices, faces


def _concatenate(scene: "trimesh.Scene"):
    """All triangle geometry of the scene in its root frame, as one vertex and one face array."""
    import trimesh

    vertices, faces, count = [], [], 0
    for node in scene.graph.nodes_geometry:
        transform, name = scene.graph[node]
        geometry = scene.geometry[name]
        if not isinstance(geometry, trimesh.Trimesh):  # point clouds, paths: no surface to cover
            continue
        v = np.asarray(geometry.vertices, dtype=np.float64)
        with np.errstate(invalid="ignore", over="ignore"):  # non-finite vertices: validate_mesh names them
            vertices.append(v @ transform[:3, :3].T + transform[:3, 3])
        faces.append(np.asarray(geometry.faces) + count)
        count += len(v)
    if not vertices:
        return np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64)
    return np.concatenate(vertices), np.concatenate(faces)


def _weld(vertices: np.ndarray, faces: np.ndarray):
    """Merge exactly equal vertex positions, keeping the order of first appearance."""
    _, first, inverse = np.unique(vertices, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)  # unique rows in order of first appearance
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return vertices[first[order]], rank[inverse.reshape(-1)][faces]


def _faces_as_int32(faces: np.ndarray, num_vertices: int) -> np.ndarray:
    """Faces as int32 (m, 3); an index too large for int32 is reported like any other out-of-range index."""
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise _core.InvalidInputError(f"faces must have shape (m, 3), got {faces.shape}")
    if faces.size and not np.issubdtype(faces.dtype, np.integer):
        raise _core.InvalidInputError(f"faces must be integers, got dtype {faces.dtype}")
    too_large = np.abs(faces.astype(np.int64)) > _INT32_MAX
    if too_large.any():
        face, corner = np.argwhere(too_large)[0]
        raise _core.MeshError(
            f"face {face} references vertex {faces[face, corner]} but the mesh has {num_vertices} vertices"
        )
    return np.ascontiguousarray(faces, dtype=np.int32)


def _first_bad_index(path: pathlib.Path, extension: str) -> Optional[str]:
    """For an OBJ or OFF file trimesh refused: the first face that references a missing vertex, if any."""
    scanners = {".obj": _first_bad_obj_index, ".off": _first_bad_off_index}
    if extension not in scanners:
        return None
    try:
        return scanners[extension](path.read_text(errors="replace").splitlines())
    except (OSError, ValueError, IndexError):  # not even well-formed enough to scan
        return None


def _first_bad_obj_index(lines: List[str]) -> Optional[str]:
    total = sum(1 for line in lines if line.startswith("v "))
    seen = face = 0
    for number, line in enumerate(lines, start=1):
        if line.startswith("v "):
            seen += 1
        elif line.startswith("f "):
            for token in line.split()[1:]:
                index = int(token.split("/")[0])
                # Positive indices count from 1; negative ones back from the last vertex read so far.
                if not (1 <= index <= total or -seen <= index <= -1):
                    return f"face {face} (line {number}) references vertex {index} but the file has {total} vertices"
            face += 1
    return None


def _first_bad_off_index(lines: List[str]) -> Optional[str]:
    rows = [(number, line.split("#")[0].split()) for number, line in enumerate(lines, start=1)]
    rows = [(number, tokens) for number, tokens in rows if tokens]
    if not rows or not re.fullmatch(r"\w*OFF", rows[0][1][0]):
        return None
    header = rows[0][1][1:] or rows[1][1]  # the counts may share the OFF line
    body = rows[1:] if rows[0][1][1:] else rows[2:]
    num_vertices, num_faces = int(header[0]), int(header[1])
    for face, (number, tokens) in enumerate(body[num_vertices : num_vertices + num_faces]):
        corners = [int(t) for t in tokens[1 : 1 + int(tokens[0])]]
        for index in corners:
            if not 0 <= index < num_vertices:
                return f"face {face} (line {number}) references vertex {index} but the file has {num_vertices} vertices"
    return None


def _doubts(mesh: Mesh) -> List[str]:
    """Reasons to doubt a valid mesh: non-manifold edges, several connected parts, an implausible size."""
    doubts = []
    _, faces = _weld(mesh.vertices, mesh.faces)  # connectivity by position, whatever the file's indexing
    edges = np.sort(faces[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
    unique_edges, uses = np.unique(edges, axis=0, return_counts=True)
    crowded = unique_edges[uses > 2]
    if len(crowded):
        doubts.append(
            f"{len(crowded)} non-manifold edge(s) shared by more than 2 faces "
            f"(first between vertices at {_position(mesh, faces, crowded[0][0])} and "
            f"{_position(mesh, faces, crowded[0][1])})"
        )
    components = _count_components(faces)
    if components > 1:
        doubts.append(f"{components} separate connected components")
    doubts += _scan_defects(mesh, faces, edges, unique_edges, uses)
    corners = mesh.vertices[mesh.faces].reshape(-1, 3)  # vertices no face uses do not count
    diagonal = float(np.linalg.norm(np.ptp(corners, axis=0)))
    low, high = PLAUSIBLE_DIAGONAL_M
    if not low <= diagonal <= high:
        doubts.append(
            f"bounding-box diagonal is {diagonal:.4g} m with units='{mesh.units}', outside "
            f"[{low:g}, {high:g}] m: are the declared units right?"
        )
    return doubts


#: A connected piece with less than this fraction of the area, beside a larger one, is scan debris.
ISLAND_AREA_FRACTION = 0.01
#: A face whose smallest angle is below this (degrees) is a sliver: its normal means little.
SLIVER_ANGLE_DEG = 1.0


def _face_components(faces: np.ndarray) -> np.ndarray:
    """Connected component label of every face (faces joined through shared vertices), numbered 0, 1, ...
    over the pieces that own a face: a vertex no face uses is no piece."""
    n = int(faces.max()) + 1
    _, label = _connected(np.concatenate([faces[:, 0], faces[:, 1]]), np.concatenate([faces[:, 1], faces[:, 2]]), n)
    return np.unique(label[faces[:, 0]], return_inverse=True)[1]


def _connected(rows: np.ndarray, cols: np.ndarray, n: int):
    """(count, label per node): connected components of the undirected graph on n nodes, edges rows[i]-cols[i]."""
    import scipy.sparse
    import scipy.sparse.csgraph

    graph = scipy.sparse.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
    return scipy.sparse.csgraph.connected_components(graph, directed=False)


def _areas(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    tri = vertices[faces]
    return 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)


def _drop_islands(mesh: Mesh):
    """The mesh without its small islands (pieces under ISLAND_AREA_FRACTION of the area), and the
    warning that says how many were dropped and how large they were. Vertices are renumbered; the
    faces kept keep their order."""
    _, welded = _weld(mesh.vertices, mesh.faces)
    label = _face_components(welded)
    area = _areas(mesh.vertices, mesh.faces)
    per_piece = np.bincount(label, weights=area)
    small = per_piece < ISLAND_AREA_FRACTION * per_piece.sum()
    if not small.any() or small.all():
        return mesh, []
    keep = ~small[label]
    used, faces = np.unique(mesh.faces[keep], return_inverse=True)
    first = np.flatnonzero(~keep)[0]
    message = (
        f"dropped {int(small.sum())} small island(s) of {int((~keep).sum())} faces in all, the largest "
        f"{1e6 * per_piece[small].max():.1f} mm^2 ({100 * per_piece[small].sum() / per_piece.sum():.2f}% of the area; "
        f"the first at {np.array2string(mesh.vertices[mesh.faces[first]].mean(axis=0), precision=4)} m)"
    )
    kept = Mesh(mesh.vertices[used], faces.reshape(-1, 3), mesh.source, mesh.units, list(mesh.warnings))
    return kept, [message]


def _scan_defects(mesh: Mesh, welded: np.ndarray, edges, unique_edges, uses) -> List[str]:
    """Duplicate vertices and faces, slivers, inconsistent orientation and holes, each with where."""
    out = []
    used = np.unique(mesh.faces)
    positions = len(np.unique(mesh.vertices[used], axis=0))
    if positions < len(used):
        out.append(
            f"{len(used) - positions} duplicate vertices (equal positions under different indices): the "
            "faces there are not joined, so the uv map cannot follow a section across them; weld them"
        )
    key = np.sort(welded, axis=1)
    _, first, counts = np.unique(key, axis=0, return_index=True, return_counts=True)
    if (counts > 1).any():
        out.append(f"{int((counts - 1).sum())} duplicate face(s) (e.g. face {int(first[counts > 1][0])} repeated)")
    tri = mesh.vertices[mesh.faces]
    smallest = np.full(len(tri), 180.0)
    for c in range(3):
        a, b = tri[:, (c + 1) % 3] - tri[:, c], tri[:, (c + 2) % 3] - tri[:, c]
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(np.linalg.norm(a, axis=1) * np.linalg.norm(b, axis=1), 1e-300)
        smallest = np.minimum(smallest, np.degrees(np.arccos(np.clip(cos, -1, 1))))
    slivers = np.flatnonzero(smallest < SLIVER_ANGLE_DEG)
    if len(slivers):
        out.append(f"{len(slivers)} sliver face(s) with an angle under {SLIVER_ANGLE_DEG:g} deg (e.g. face {slivers[0]})")
    directed = welded[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    _, inverse, count = np.unique(directed, axis=0, return_inverse=True, return_counts=True)
    _, undirected = np.unique(edges, axis=0, return_inverse=True)  # edges: the same rows, sorted
    manifold = uses[undirected.reshape(-1)] == 2  # a non-manifold edge is reported above
    repeated = np.flatnonzero((count[inverse.reshape(-1)] > 1) & manifold)
    if len(repeated):
        face = int(repeated[0] // 3)
        out.append(
            f"inconsistently oriented faces: {len(repeated) // 2} edge(s) run the same way in both their faces "
            f"(first in face {face}, at {np.array2string(tri[face].mean(axis=0), precision=4)} m): the normals flip "
            "there; orient the mesh consistently"
        )
    out += _holes(mesh, welded, unique_edges[uses == 1])
    return out


def _holes(mesh: Mesh, welded: np.ndarray, boundary: np.ndarray) -> List[str]:
    """The boundary loops of each piece other than its outline (the loop of largest extent)."""
    if len(boundary) == 0:
        return []
    position = np.zeros((int(welded.max()) + 1, 3))
    position[welded.reshape(-1)] = mesh.vertices[mesh.faces.reshape(-1)]
    n = len(position)
    _, loop = _connected(boundary[:, 0], boundary[:, 1], n)
    ends = np.unique(boundary)
    piece = np.zeros(n, dtype=int)
    piece[welded.reshape(-1)] = np.repeat(_face_components(welded), 3)
    holes = []
    for p in np.unique(piece[ends]):
        loops = [ends[(loop[ends] == k) & (piece[ends] == p)] for k in np.unique(loop[ends][piece[ends] == p])]
        extent = [float(np.linalg.norm(np.ptp(position[v], axis=0))) for v in loops]
        outline = int(np.argmax(extent))
        holes += [(extent[i], position[v].mean(axis=0)) for i, v in enumerate(loops) if i != outline]
    if not holes:
        return []
    holes.sort(key=lambda h: -h[0])
    listed = "; ".join(f"{1e3 * size:.1f} mm across at {np.array2string(at, precision=4)} m" for size, at in holes[:3])
    more = f" and {len(holes) - 3} more" if len(holes) > 3 else ""
    return [f"{len(holes)} hole(s) in the surface (the uv grid stops at their edges): {listed}{more}"]


def _position(mesh: Mesh, welded_faces: np.ndarray, welded_vertex: int) -> str:
    """Coordinates (metres) of a welded vertex, for a message."""
    face, corner = np.argwhere(welded_faces == welded_vertex)[0]
    return np.array2string(mesh.vertices[mesh.faces[face, corner]], precision=4)


def _count_components(faces: np.ndarray) -> int:
    """Number of connected components of the faces, joined through shared vertices."""
    used, compact = np.unique(faces, return_inverse=True)
    compact = compact.reshape(faces.shape)
    rows = np.concatenate([compact[:, 0], compact[:, 1]])
    count, _ = _connected(rows, np.concatenate([compact[:, 1], compact[:, 2]]), len(used))
    return int(count)
