"""The surface of a Tet10 mesh: boundary faces, outward normals, nodal areas.

What turns nodal velocities into the normal velocities and areas a radiated-noise
estimate needs (:mod:`flexgear.analysis.acoustics`): for every *surface point* p
(a mesh node on the surface, see "Creases" below) an outward unit normal n_p and
an area A_p, so that the normal velocity is v_n,p = v(node_p) · n_p and
Σ_p A_p v_n,p² approximates ∫ v_n² dA.

Read top to bottom: the 6-node triangle (shape functions, quadrature, lumping) →
boundary faces of the tetrahedra, oriented outward → creases → :class:`Surface`
and :func:`outer_surface`.

Faces
-----
A boundary face is a face of exactly one Tet10 (:data:`~flexgear.fe.shaft_mesh.TET10_FACES`),
a 6-node triangle (Tri6): corners 0–2, then the mid-side nodes of the corner edges
(0,1), (1,2), (0,2). Every face is ordered so that its parametric normal
x_ξ × x_η points away from its element's interior (the fourth corner of the
element lies behind it). For a hollow body the inner walls are boundary faces too;
leave them out with ``exclude``.

Tri6 geometry (Zienkiewicz, Taylor & Zhu, "The Finite Element Method: Its Basis
and Fundamentals", 7th ed., 2013: the quadratic triangle, integration over element
surfaces): x(ξ, η) = Σ_a N_a(ξ, η) X_a with corner functions N = L(2L − 1) and
mid-side functions N = 4 L_a L_b (L0 = 1 − ξ − η, L1 = ξ, L2 = η); the area
element is dA = |x_ξ × x_η| dξ dη and n dA = (x_ξ × x_η) dξ dη. The mid-side
nodes of a curved boundary (gmsh puts them on the geometry) make the face curved;
all integrals below use that curved geometry.

Nodal area: the lumping
-----------------------
The consistent nodal area of node a is ∫ N_a dA (the nodal load of a unit
pressure). On a flat Tri6 of area A it is 0 for the corners and A/3 for the
mid-side nodes (Zienkiewicz, Taylor & Zhu 2013, quadratic triangle), and the row sums of the
face's consistent "mass" matrix ∫ N_a N_b dA are the same numbers (Σ_b N_b = 1),
so row-sum lumping gives the corners zero too. An ERP Σ A_p v_n,p² with those
weights would ignore every corner node's velocity (a mode with its mid-side nodes
at rest would radiate nothing).

Chosen instead: the **3-node sub-triangle split**. The reference triangle is cut
at its mid-side nodes into four sub-triangles (three at the corners, one in the
middle); on each, the node's weight function φ_a is the linear (3-node) hat
function, and the node's area is the exact integral over the curved face::

    A_a = ∫ φ_a dA,        a_a = ∫ φ_a n dA   (its area vector)

On a flat face of area A this gives A/12 to each corner and A/4 to each mid-side
node (row-sum lumping of the four linear sub-triangles, each giving a third of
its area to its vertices). Why this one:

* every weight is positive, so every node's velocity counts;
* Σ_a φ_a = 1, so the node areas of a face add up to its exact area and its area
  vectors to its exact ∫ n dA: the total area is exact, and the area vectors of a
  closed surface sum to zero (divergence theorem) to round-off, curved or not;
* like the consistent weights it integrates functions linear on the face
  exactly (3a + 3b = 1 with the symmetric corner / mid-side weights a, b and the
  mid-side nodes at the edge midpoints), so the volume flux Σ A_p n_p · v of a
  linear velocity field through a flat-faced closed surface is exact.

The alternative diagonal scaling of Hinton, Rock & Zienkiewicz (1976, "A note on
mass lumping and related processes in the finite element method", Earthquake
Eng. Struct. Dyn. 4, 245–249) gives A/19 and 16A/57 on a flat face: also positive,
slightly closer to the consistent weights, but it has no partition of unity on a
curved face (its area vectors do not add up to ∫ n dA there).

Quadrature: on each sub-triangle the 7-point degree-5 rule of Radon (1948; listed
by Dunavant, "High degree efficient symmetrical Gaussian quadrature rules for the
triangle", Int. J. Numer. Methods Eng. 21, 1129–1148, 1985). Exact for the
polynomial integrands (φ_a n dA is of degree 3, N_a dA on a flat face of degree 2);
the curved area element |x_ξ × x_η| is not a polynomial and is integrated to
the rule's accuracy.

Creases
-------
A nodal normal averaged over the faces around a node is right on a smooth
surface and wrong at an edge of the body: at a box edge it points diagonally, and
a box translating along x would then radiate from its side faces. So a node is
split into one surface point per smooth sheet around it. Two faces sharing a mesh
edge are on one sheet when their normals *at that edge's mid-side node* differ by
less than ``feature_angle`` (default :data:`DEFAULT_FEATURE_ANGLE`); the faces
around a node fall into sheets as the connected components of that relation (a
node on a smooth surface keeps one point, a box edge node gets two, a box corner
three). Comparing the normals at the shared edge, not the faces' mean normals,
separates a real crease from a coarse curved surface: the quadratic faces of a
curved wall meet almost tangentially (gmsh places their mid-side nodes on the
geometry), and only straightened (chord) faces meet at the facet angle, 360°/n
for n faces around a circle (45° at n = 8). On a gmsh Tet10 tube (h = d/4) the
lateral and bore surfaces stay one sheet even at 20°, only the rim circles split.
A point's normal is the direction of the sum of its incidences' area vectors
(the area-weighted nodal normal, Max, "Weights for computing vertex normals from
facet normals", J. Graphics Tools 4(2), 1–6, 1999); its area is the sum of their
areas A_a. With ``feature_angle=None`` every surface node is one point.

Units: SI (m, m²). Vectorised over faces (no per-face Python loop).
"""
from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

from flexgear.fe.shaft_mesh import TET10_FACES

__all__ = [
    "DEFAULT_FEATURE_ANGLE",
    "TRI6_EDGES",
    "Surface",
    "boundary_faces",
    "face_integrals",
    "outer_surface",
    "surface_of",
    "tri6_shape",
]

#: Default crease angle [deg]: faces whose normals at their shared edge differ by
#: more are on different sheets (see the module docstring, "Creases").
DEFAULT_FEATURE_ANGLE = 45.0

#: Tri6 face edges: (corner, corner, mid-side node), local indices.
TRI6_EDGES = ((0, 1, 3), (1, 2, 4), (0, 2, 5))

# reference coordinates (ξ, η) of the six Tri6 nodes
_TRI6_REF = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.5, 0.0], [0.5, 0.5], [0.0, 0.5]])
# the four 3-node sub-triangles of a Tri6 (local node indices, counter-clockwise)
_SUBTRIANGLES = ((0, 3, 5), (3, 1, 4), (5, 4, 2), (3, 4, 5))
# the element corner opposite each face of TET10_FACES
_OPPOSITE_CORNER = np.array([3, 2, 1, 0])
# a Tri6 read the other way round: corners 0, 2, 1, mid-sides of (0,2), (2,1), (0,1)
_REVERSED = np.array([0, 2, 1, 5, 4, 3])


# --------------------------------------------------------------------------- #
# 1. The 6-node triangle
# --------------------------------------------------------------------------- #
def tri6_shape(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Tri6 shape functions and their reference gradients at points (ξ, η).

    Corners N_i = L_i (2 L_i − 1), mid-side nodes N = 4 L_a L_b for the edges
    (0,1), (1,2), (0,2), with L0 = 1 − ξ − η, L1 = ξ, L2 = η (Zienkiewicz, Taylor
    & Zhu 2013, quadratic triangle).

    Parameters
    ----------
    xi : (q, 2) reference coordinates

    Returns
    -------
    N : (q, 6); dN : (q, 6, 2), derivatives with respect to (ξ, η)
    """
    xi = np.atleast_2d(np.asarray(xi, dtype=float))
    L = np.column_stack([1.0 - xi[:, 0] - xi[:, 1], xi[:, 0], xi[:, 1]])
    dL = np.array([[-1.0, -1.0], [1.0, 0.0], [0.0, 1.0]])  # d L_k / d(ξ, η)
    q = xi.shape[0]
    N = np.empty((q, 6))
    dNdL = np.zeros((q, 6, 3))
    for i in range(3):
        N[:, i] = L[:, i] * (2.0 * L[:, i] - 1.0)
        dNdL[:, i, i] = 4.0 * L[:, i] - 1.0
    for i, j, m in TRI6_EDGES:
        N[:, m] = 4.0 * L[:, i] * L[:, j]
        dNdL[:, m, i] = 4.0 * L[:, j]
        dNdL[:, m, j] = 4.0 * L[:, i]
    return N, dNdL @ dL


def _radon7() -> tuple[np.ndarray, np.ndarray]:
    """Radon's 7-point degree-5 rule: barycentric points (7, 3), weights summing to 1
    (Dunavant 1985, rule of degree 5)."""
    s = math.sqrt(15.0)
    pts = [np.full(3, 1.0 / 3.0)]
    wts = [9.0 / 40.0]
    for a, w in (((6.0 - s) / 21.0, (155.0 - s) / 1200.0), ((6.0 + s) / 21.0, (155.0 + s) / 1200.0)):
        for k in range(3):
            p = np.full(3, a)
            p[k] = 1.0 - 2.0 * a
            pts.append(p)
            wts.append(w)
    return np.array(pts), np.array(wts)


def _face_rule() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Radon's rule on each sub-triangle: reference points (28, 2), weights (28,)
    summing to ½ (the reference area), and the sub-triangle hat functions φ (28, 6)."""
    bary, w = _radon7()
    points, weights, phi = [], [], []
    for tri in _SUBTRIANGLES:
        points.append(bary @ _TRI6_REF[list(tri)])
        weights.append(w * 0.125)  # each sub-triangle is a quarter of the area ½
        p = np.zeros((bary.shape[0], 6))
        p[:, list(tri)] = bary
        phi.append(p)
    return np.vstack(points), np.concatenate(weights), np.vstack(phi)


_RULE_POINTS, _RULE_WEIGHTS, _RULE_PHI = _face_rule()
_RULE_N, _RULE_DN = tri6_shape(_RULE_POINTS)
_, _MID_DN = tri6_shape(_TRI6_REF[[m for _, _, m in TRI6_EDGES]])  # at the mid-side nodes


@dataclass(frozen=True)
class FaceIntegrals:
    """Integrals over Tri6 faces (curved geometry), see the module docstring.

    Attributes
    ----------
    area : (f,) ∫ dA [m²]
    area_vector : (f, 3) ∫ n dA [m²] (along the parametric normal x_ξ × x_η)
    node_area : (f, 6) lumped node areas ∫ φ_a dA [m²] (sub-triangle split)
    node_area_vector : (f, 6, 3) ∫ φ_a n dA [m²]
    consistent : (f, 6) ∫ N_a dA [m²] (0 for flat-face corners)
    """

    area: np.ndarray
    area_vector: np.ndarray
    node_area: np.ndarray
    node_area_vector: np.ndarray
    consistent: np.ndarray


def face_integrals(X: np.ndarray) -> FaceIntegrals:
    """Areas, area vectors and nodal weights of Tri6 faces with node coordinates X.

    Parameters
    ----------
    X : (f, 6, 3) node coordinates [m], Tri6 order (corners, then the mid-side
        nodes of (0,1), (1,2), (0,2))

    Returns
    -------
    FaceIntegrals
        the normal is x_ξ × x_η: counter-clockwise corners seen from its tip.
    """
    X = np.asarray(X, dtype=float)
    J = _parametric_normals(X, _RULE_DN)  # (f, q, 3), |J| = dA / (dξ dη)
    dA = np.linalg.norm(J, axis=2) * _RULE_WEIGHTS  # (f, q)
    Jw = J * _RULE_WEIGHTS[:, None]
    return FaceIntegrals(
        area=dA.sum(axis=1),
        area_vector=Jw.sum(axis=1),
        node_area=dA @ _RULE_PHI,
        node_area_vector=np.matmul(_RULE_PHI.T, Jw),
        consistent=dA @ _RULE_N,
    )


def _parametric_normals(X: np.ndarray, dN: np.ndarray) -> np.ndarray:
    """x_ξ × x_η (f, q, 3) at the points whose shape-function gradients are dN (q, 6, 2)."""
    x_xi = np.matmul(dN[:, :, 0], X)  # (f, q, 3)
    x_eta = np.matmul(dN[:, :, 1], X)
    return np.cross(x_xi, x_eta)


# --------------------------------------------------------------------------- #
# 2. Boundary faces, oriented outward
# --------------------------------------------------------------------------- #
def _row_keys(corners: np.ndarray, n_nodes: int) -> np.ndarray:
    """One integer per sorted corner triple (a 1-D key is much faster to sort than rows)."""
    c = np.sort(corners, axis=1).astype(np.int64)
    if n_nodes ** 3 < 2 ** 63:
        return (c[:, 0] * n_nodes + c[:, 1]) * n_nodes + c[:, 2]
    return np.unique(c, axis=0, return_inverse=True)[1].ravel()


def boundary_faces(nodes: np.ndarray, elements: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The faces of one element only, each ordered so its normal points outward.

    A face's orientation is taken from its element: the corner of the element not
    on the face must lie behind the face's corner plane, (X_opp − X_0) ·
    ((X_1 − X_0) × (X_2 − X_0)) < 0; otherwise the face is read the other way
    round. Either sign of element volume is handled.

    Parameters
    ----------
    nodes : (n, 3) node coordinates [m]
    elements : (m, 10) Tet10 node indices, gmsh order

    Returns
    -------
    faces : (f, 6) int64 Tri6 node indices (corners, then mid-sides of (0,1),
        (1,2), (0,2)), in the order the element faces first occur
    owners : (f,) int64 index of each face's element

    Raises
    ------
    ValueError : bad shapes, or a degenerate element (its corners in one plane).
    """
    nodes = np.asarray(nodes, dtype=float)
    elements = np.asarray(elements, dtype=np.int64)
    if nodes.ndim != 2 or nodes.shape[1] != 3:
        raise ValueError(f"nodes must be (n, 3), got {nodes.shape}")
    if elements.ndim != 2 or elements.shape[1] != 10 or elements.shape[0] == 0:
        raise ValueError(f"elements must be (m, 10) Tet10 node indices, got {elements.shape}")
    if elements.min() < 0 or elements.max() >= nodes.shape[0]:
        raise ValueError("element node index out of range")
    every = elements[:, np.asarray(TET10_FACES)].reshape(-1, 6)
    _, first, count = np.unique(_row_keys(every[:, :3], nodes.shape[0]), return_index=True,
                                return_counts=True)
    which = np.sort(first[count == 1])
    faces = every[which]
    owners = which // 4
    opposite = elements[owners, _OPPOSITE_CORNER[which % 4]]
    c = nodes[faces[:, :3]]
    side = np.einsum("fi,fi->f", np.cross(c[:, 1] - c[:, 0], c[:, 2] - c[:, 0]), nodes[opposite] - c[:, 0])
    scale = np.linalg.norm(c[:, 1] - c[:, 0], axis=1) ** 3
    if np.any(np.abs(side) <= 1e-12 * scale):
        bad = int(owners[np.argmin(np.abs(side) / scale)])
        raise ValueError(f"element {bad} is degenerate (its four corners lie in one plane)")
    flip = side > 0.0
    faces[flip] = faces[flip][:, _REVERSED]
    return faces, owners


# --------------------------------------------------------------------------- #
# 3. Creases: which face corners around a node form one surface point
# --------------------------------------------------------------------------- #
def _sheets(faces: np.ndarray, mid_normals: np.ndarray, feature_angle: float | None) -> np.ndarray:
    """(f, 6) label of the surface point of every face node: equal labels = one point.

    Face nodes are joined across every mesh edge shared by exactly two faces whose
    unit normals at the edge's mid-side node, ``mid_normals`` (f, 3, 3) per edge of
    :data:`TRI6_EDGES`, make an angle below ``feature_angle`` [deg]; labels are the
    connected components. ``None`` joins nothing and labels by node.
    """
    f = faces.shape[0]
    if feature_angle is None:
        return faces.copy()
    edges = np.asarray(TRI6_EDGES)
    mids = faces[:, edges[:, 2]].ravel()  # a mesh edge is identified by its mid-side node
    order = np.argsort(mids, kind="stable")
    s = mids[order]
    same_next = s[1:] == s[:-1]
    pair = same_next.copy()
    pair[1:] &= ~same_next[:-1]  # not the second of a run ...
    pair[:-1] &= ~same_next[1:]  # ... nor the start of a run of three or more
    k = np.flatnonzero(pair)
    a, b = order[k], order[k + 1]  # edge incidences: face * 3 + local edge
    fa, ea, fb, eb = a // 3, a % 3, b // 3, b % 3
    cos = np.einsum("pi,pi->p", mid_normals[fa, ea], mid_normals[fb, eb])
    keep = cos > math.cos(math.radians(float(feature_angle)))
    fa, ea, fb, eb = fa[keep], ea[keep], fb[keep], eb[keep]
    ia, ja, ma = edges[ea, 0], edges[ea, 1], edges[ea, 2]
    ib, jb, mb = edges[eb, 0], edges[eb, 1], edges[eb, 2]
    same = faces[fa, ia] == faces[fb, ib]
    src = np.concatenate([6 * fa + ma, 6 * fa + ia, 6 * fa + ja])
    dst = np.concatenate([6 * fb + mb, 6 * fb + np.where(same, ib, jb), 6 * fb + np.where(same, jb, ib)])
    graph = scipy.sparse.coo_matrix((np.ones(src.size, dtype=np.int8), (src, dst)), shape=(6 * f, 6 * f))
    _, labels = scipy.sparse.csgraph.connected_components(graph, directed=False)
    return labels.reshape(f, 6)


# --------------------------------------------------------------------------- #
# 4. The surface
# --------------------------------------------------------------------------- #
def _frozen(a: np.ndarray) -> np.ndarray:
    a = np.ascontiguousarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Surface:
    """The (selected) boundary of a Tet10 mesh, as faces and as surface points.

    Attributes
    ----------
    faces : (f, 6) Tri6 node indices, ordered so x_ξ × x_η points outward
    owners : (f,) element of each face
    face_areas : (f,) area of each (curved) face [m²]
    face_normals : (f, 3) outward unit mean normal ∫ n dA / |∫ n dA| of each face
    nodes : (k,) mesh node of each surface point, ascending; a node appears once
        per smooth sheet around it (twice on an edge of the body, three times at a
        corner; module docstring, "Creases")
    areas : (k,) area A_p of each point [m²] (sub-triangle lumping); they sum to
        the total face area
    normals : (k, 3) outward unit normal n_p of each point
    area_vectors : (k, 3) Σ ∫ φ_a n dA of each point [m²]: along ``normals``, of
        length at most ``areas`` (equal on a flat sheet); they sum to zero over a
        closed surface
    n_mesh_nodes : number of nodes of the mesh (the velocity arrays' length)
    feature_angle : crease angle used [deg], or None (no splitting)
    """

    faces: np.ndarray
    owners: np.ndarray
    face_areas: np.ndarray
    face_normals: np.ndarray
    nodes: np.ndarray
    areas: np.ndarray
    normals: np.ndarray
    area_vectors: np.ndarray
    n_mesh_nodes: int
    feature_angle: float | None = DEFAULT_FEATURE_ANGLE

    @property
    def n_points(self) -> int:
        return int(self.nodes.size)

    @property
    def total_area(self) -> float:
        """Σ A_p = Σ face areas [m²]."""
        return float(np.sum(self.areas))

    def normal_velocity(self, velocity) -> np.ndarray:
        """Outward normal velocities v_n,p = v(node_p) · n_p [m/s].

        Parameters
        ----------
        velocity : nodal velocities [m/s] of the whole mesh, shape (..., n, 3), or
            (..., 3n) with interleaved DOFs (x, y, z per node, the assembler's
            layout), e.g. (samples, n, 3)

        Returns
        -------
        (..., k) normal velocity of every surface point
        """
        v = np.asarray(velocity, dtype=float)
        n = self.n_mesh_nodes
        if v.shape[-1:] == (3 * n,) and v.shape[-2:] != (n, 3):
            v = v.reshape(v.shape[:-1] + (n, 3))
        if v.shape[-2:] != (n, 3):
            raise ValueError(f"velocity must have shape (..., {n}, 3) or (..., {3 * n}), got {v.shape}")
        return np.einsum("...pi,pi->...p", v[..., self.nodes, :], self.normals)

    def normal_operator(self) -> scipy.sparse.csr_matrix:
        """(k, 3n) sparse P with v_n = P @ v for interleaved nodal DOFs v (3n,).

        For a reduced body with nodal velocities v = Φ q̇ (Φ: (3n, m) mode shapes),
        ``P @ Φ`` (k, m) gives the normal velocities from the modal velocities:
        v_n(t) = (P Φ) q̇(t).
        """
        k = self.n_points
        rows = np.repeat(np.arange(k), 3)
        cols = (3 * self.nodes[:, None] + np.arange(3)).ravel()
        return scipy.sparse.csr_matrix((self.normals.ravel(), (rows, cols)), shape=(k, 3 * self.n_mesh_nodes))


def outer_surface(nodes, elements, *, exclude: Callable[[np.ndarray], np.ndarray] | None = None,
                  select: Callable[[np.ndarray], np.ndarray] | None = None,
                  feature_angle: float | None = DEFAULT_FEATURE_ANGLE) -> Surface:
    """The boundary of a Tet10 mesh with outward normals and lumped nodal areas.

    Parameters
    ----------
    nodes : (n, 3) node coordinates [m]
    elements : (m, 10) Tet10 node indices, gmsh order
        (:data:`~flexgear.fe.shaft_mesh.TET10_EDGES`)
    exclude : optional predicate on node coordinates, ``exclude(X)`` with X (q, 3)
        [m] returning (q,) bool: True for nodes on a part of the boundary to leave
        out. A face is left out when all six of its nodes are (so a bore or a
        mounting-foot bottom goes, the faces meeting it at its rim stay), e.g.
        ``lambda X: np.abs(X[:, 2] - z_foot) < 1e-9``
    select : optional predicate of the same form: True for nodes of the part to
        keep; a face is kept only when all six of its nodes are (restricts the
        surface to a region, e.g. one wall). Applied together with ``exclude``.
    feature_angle : crease angle [deg] in (0, 180) at which the surface points
        split (module docstring, "Creases"), or None for one point per node

    Returns
    -------
    Surface

    Raises
    ------
    ValueError : bad shapes, a degenerate element, no face left, a bad
        ``feature_angle``, or a point whose area vectors cancel (a knife edge seen
        as smooth: lower ``feature_angle``).
    """
    if feature_angle is not None and not (0.0 < float(feature_angle) < 180.0):
        raise ValueError(f"feature_angle must be in (0, 180) degrees or None, got {feature_angle!r}")
    nodes = np.asarray(nodes, dtype=float)
    faces, owners = boundary_faces(nodes, elements)
    keep = np.ones(faces.shape[0], dtype=bool)
    if exclude is not None:
        keep &= ~_node_test(exclude, nodes, faces, "exclude").all(axis=1)
    if select is not None:
        keep &= _node_test(select, nodes, faces, "select").all(axis=1)
    faces, owners = faces[keep], owners[keep]
    if faces.shape[0] == 0:
        raise ValueError("no boundary face left")
    X = nodes[faces]
    fi = face_integrals(X)
    mid_normals = _parametric_normals(X, _MID_DN)
    mid_normals /= np.linalg.norm(mid_normals, axis=2, keepdims=True)
    labels = _sheets(faces, mid_normals, feature_angle)

    # one point per label; accumulate, then order by node and, at a crease, by normal
    _, first, point = np.unique(labels.ravel(), return_index=True, return_inverse=True)
    point = point.ravel()
    k = first.size
    areas = np.bincount(point, weights=fi.node_area.ravel(), minlength=k)
    vec = np.column_stack([np.bincount(point, weights=fi.node_area_vector[..., c].ravel(), minlength=k)
                           for c in range(3)])
    point_node = faces.ravel()[first]
    length = np.linalg.norm(vec, axis=1)
    if np.any(length <= 1e-9 * areas):
        p = int(np.argmin(length / areas))
        raise ValueError(f"the area vectors at node {int(point_node[p])} cancel: the surface folds "
                         "back on itself there; use a smaller feature_angle")
    normals = vec / length[:, None]
    key = np.round(normals, 6)  # round-off must not decide the order of a node's points
    order = np.lexsort((key[:, 2], key[:, 1], key[:, 0], point_node))
    point_node, areas, vec, normals = point_node[order], areas[order], vec[order], normals[order]
    return Surface(
        faces=_frozen(faces), owners=_frozen(owners), face_areas=_frozen(fi.area),
        face_normals=_frozen(fi.area_vector / np.linalg.norm(fi.area_vector, axis=1, keepdims=True)),
        nodes=_frozen(point_node), areas=_frozen(areas), normals=_frozen(normals),
        area_vectors=_frozen(vec), n_mesh_nodes=int(nodes.shape[0]),
        feature_angle=None if feature_angle is None else float(feature_angle),
    )


def _node_test(predicate, nodes: np.ndarray, faces: np.ndarray, name: str) -> np.ndarray:
    """(f, 6) bool: ``predicate`` at the coordinates of every face node."""
    out = np.asarray(predicate(nodes[faces.ravel()]), dtype=bool)
    if out.shape != (faces.size,):
        raise ValueError(f"{name} must return one bool per node, shape ({faces.size},), got {out.shape}")
    return out.reshape(faces.shape)


def surface_of(mesh, **kw) -> Surface:
    """:func:`outer_surface` of a mesh object with ``nodes`` and ``elements``
    (a :class:`~flexgear.fe.shaft_mesh.FeMesh`); ``kw``: ``exclude``, ``select``,
    ``feature_angle``."""
    return outer_surface(mesh.nodes, mesh.elements, **kw)
