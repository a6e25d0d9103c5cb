"""Element-level mathematics: patch tests, exact integrals, a convergence rate."""

import numpy as np
import pytest
import scipy.linalg as sla
import scipy.sparse as sp

from fincli.fem import assembly as asm
from fincli.fem.elements import p2_nodes, p2_shape
from fincli.strip.system import assemble
from fincli.geometry import build_mesh

from conftest import make_case

D_ISO = np.array([[3.0, 1.0, 0.0], [1.0, 3.0, 0.0], [0.0, 0.0, 1.0]])


def square_mesh(n):
    """Structured right-triangle mesh of the unit square, n cells a side."""
    x = np.linspace(0, 1, n + 1)
    X, Y = np.meshgrid(x, x, indexing="ij")
    pts = np.stack([X.ravel(), Y.ravel()], 1)
    idx = np.arange((n + 1) ** 2).reshape(n + 1, n + 1)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()
    tri = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    return pts, tri


def test_p2_shape_functions_partition_unity_and_nodality():
    ref = np.array([[0, 0], [1, 0], [0, 1], [0.5, 0], [0.5, 0.5], [0, 0.5]], float)
    N, dN = p2_shape(ref)
    np.testing.assert_allclose(N, np.eye(6), atol=1e-14)
    xi = np.random.default_rng(0).random((7, 2)) * 0.5
    N, dN = p2_shape(xi)
    np.testing.assert_allclose(N.sum(1), 1.0, atol=1e-14)
    np.testing.assert_allclose(dN.sum(1), 0.0, atol=1e-13)


@pytest.fixture(scope="module")
def fin_free():
    """The P2 fin of a 2-ply case with no clamp (for rigid-body checks)."""
    case = make_case([(0.3, 0), (0.2, 90)], "mesh: {fin_size: 2.0e-3, far_size: 0.3}\n")
    return assemble(case, build_mesh(case), water=True, clamp=False)


def test_rigid_body_motions_have_zero_strain_energy(fin_free):
    s = fin_free
    x, y = s.u_nodes[:, 0], s.u_nodes[:, 1]
    for u in (np.stack([np.ones_like(x), 0 * x], 1), np.stack([0 * x, np.ones_like(x)], 1),
              np.stack([-y + 1.0, x - 2.0], 1)):
        v = u.ravel()
        energy = v @ (s.K @ v)
        scale = np.abs(s.K).sum() * (v @ v) / len(v)
        assert abs(energy) < 1e-12 * scale


def test_linear_field_is_reproduced_exactly():
    """Prescribe u = A x + b on the boundary of a patch of distorted elements; the interior
    solution is the same linear field to round-off (the patch test)."""
    pts, tri = square_mesh(4)
    rng = np.random.default_rng(1)
    inner = (pts[:, 0] > 0) & (pts[:, 0] < 1) & (pts[:, 1] > 0) & (pts[:, 1] < 1)
    pts = pts + inner[:, None] * rng.uniform(-0.08, 0.08, pts.shape)
    nodes, tri6, _, _ = p2_nodes(pts, tri)
    K = asm.elasticity_stiffness(nodes, tri6, np.broadcast_to(D_ISO, (len(tri6), 3, 3)))
    A, b = np.array([[1e-3, 2e-3], [-5e-4, 3e-3]]), np.array([0.1, -0.2])
    exact = (nodes @ A.T + b).ravel()
    bnd = np.isclose(nodes[:, 0], 0) | np.isclose(nodes[:, 0], 1) | np.isclose(nodes[:, 1], 0) | np.isclose(nodes[:, 1], 1)
    fixed = np.repeat(bnd, 2)
    free = ~fixed
    u = exact.copy()
    Kc = K.tocsr()
    rhs = -Kc[free][:, fixed] @ exact[fixed]
    u[free] = sp.linalg.spsolve(Kc[free][:, free].tocsc(), rhs)
    np.testing.assert_allclose(u, exact, atol=1e-13)


def test_mass_and_coupling_integrate_exactly(fin_free):
    s = fin_free
    case = s.case
    mass = sum(p.length * p.thickness for p in case.fin.layers) * case.materials["ply"].density
    ones_x = np.zeros(2 * len(s.u_nodes))
    ones_x[0::2] = 1.0
    Mfull = asm.vector_mass(s.u_nodes, s.tri6, np.full(len(s.tri6), case.materials["ply"].density))
    assert ones_x @ (Mfull @ ones_x) == pytest.approx(mass, rel=1e-12)
    # sum_j (C^T u)_j = int_Gamma u . n: zero for a translation, 2 A for u = (x, y) (divergence).
    area = sum(p.length * p.thickness for p in case.fin.layers)
    Cfull = s.C  # clamp=False: every fin dof is free
    u = s.u_nodes.ravel()
    assert (Cfull.T @ u).sum() == pytest.approx(2 * area, rel=1e-10)
    assert abs((Cfull.T @ ones_x).sum()) < 1e-12 * area


def test_water_matrices():
    pts, tri = square_mesh(6)
    H = asm.p1_laplace(pts, tri, 2.0)
    Q = asm.p1_mass(pts, tri, 3.0)
    one = np.ones(len(pts))
    np.testing.assert_allclose(H @ one, 0.0, atol=1e-12)
    assert one @ Q @ one == pytest.approx(3.0)
    # int grad(x) . grad(x) over the unit square = 1 (times the coefficient).
    assert pts[:, 0] @ H @ pts[:, 0] == pytest.approx(2.0)


def sliding_square_lowest(n):
    """Lowest eigenvalue of P2 elasticity on the unit square with u_n = 0 on every side."""
    pts, tri = square_mesh(n)
    nodes, tri6, _, _ = p2_nodes(pts, tri)
    K = asm.elasticity_stiffness(nodes, tri6, np.broadcast_to(D_ISO, (len(tri6), 3, 3)))
    M = asm.vector_mass(nodes, tri6, np.ones(len(tri6)))
    fixed = np.zeros(2 * len(nodes), bool)
    fixed[0::2] = np.isclose(nodes[:, 0], 0) | np.isclose(nodes[:, 0], 1)
    fixed[1::2] = np.isclose(nodes[:, 1], 0) | np.isclose(nodes[:, 1], 1)
    f = ~fixed
    w = sla.eigh(K[f][:, f].toarray(), M[f][:, f].toarray(), eigvals_only=True, subset_by_index=[0, 0])
    return w[0]


def test_p2_eigenvalue_converges_at_h4_on_a_smooth_problem():
    """Sliding walls: the modes are trigonometric, lambda_1 = min(2 mu, lambda + 2 mu) pi^2 / rho."""
    exact = min(2 * D_ISO[2, 2], D_ISO[0, 0]) * np.pi ** 2
    ns = [4, 8, 16]
    err = [abs(sliding_square_lowest(n) - exact) / exact for n in ns]
    rate = np.polyfit(np.log(1.0 / np.array(ns)), np.log(err), 1)[0]
    assert rate > 3.5, (err, rate)
    assert err[-1] < 1e-4


def _textbook_stiffness(nodes, tri6, D):
    """K_e = sum_q w_q |J| B_q^T D B_q with the strain matrix B built entry by entry: the
    reference the assembled stiffness (reference tensors, one matrix product) must equal."""
    from fincli.fem.elements import affine_jacobians, inverse_2x2, triangle_rule

    xi, w = triangle_rule(2)
    _, dN = p2_shape(xi)
    J, det = affine_jacobians(nodes, tri6[:, :3])
    Jinv = inverse_2x2(J, det)
    Ke = np.zeros((len(tri6), 12, 12))
    for q in range(len(w)):
        G = np.einsum("kr,erj->ekj", dN[q], Jinv)
        B = np.zeros((len(tri6), 3, 12))
        B[:, 0, 0::2], B[:, 1, 1::2] = G[..., 0], G[..., 1]
        B[:, 2, 0::2], B[:, 2, 1::2] = G[..., 1], G[..., 0]
        Ke += w[q] * np.abs(det)[:, None, None] * np.einsum("eai,eab,ebj->eij", B, D, B)
    dofs = np.stack([2 * tri6, 2 * tri6 + 1], axis=2).reshape(len(tri6), -1)
    n = 2 * len(nodes)
    rows = np.repeat(dofs, 12, axis=1).ravel()
    cols = np.tile(dofs, (1, 12)).ravel()
    return sp.coo_matrix((Ke.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def test_stiffness_equals_the_textbook_quadrature_on_distorted_elements():
    """A fully anisotropic D (shear coupled, different per element) on distorted triangles."""
    pts, tri = square_mesh(5)
    rng = np.random.default_rng(3)
    inner = (pts[:, 0] > 0) & (pts[:, 0] < 1) & (pts[:, 1] > 0) & (pts[:, 1] < 1)
    pts = pts + inner[:, None] * rng.uniform(-0.07, 0.07, pts.shape)
    nodes, tri6, _, _ = p2_nodes(pts, tri)
    A = rng.standard_normal((len(tri6), 3, 3))
    D = np.einsum("eij,ekj->eik", A, A) + 0.5 * np.eye(3)
    K = asm.elasticity_stiffness(nodes, tri6, D)
    ref = _textbook_stiffness(nodes, tri6, D)
    assert abs(K - ref).max() < 1e-13 * abs(ref).max()
    assert K.nnz == ref.nnz


def test_pattern_assembles_like_coo_with_constrained_nodes():
    """Scalar, 2 x 2 block and per-component assembly through a Pattern, with some nodes
    dropped, against COO assembly of the same element matrices and slicing."""
    pts, tri = square_mesh(4)
    nodes, tri6, _, _ = p2_nodes(pts, tri)
    rng = np.random.default_rng(5)
    nn, ne = len(nodes), len(tri6)
    keep = np.flatnonzero(rng.random(nn) > 0.2)
    node_map = asm.reduced_numbering(nn, keep)
    pat = asm.Pattern(tri6, nn, node_map)

    def coo(vals, rdofs, n):
        rows = np.repeat(rdofs, rdofs.shape[1], axis=1).ravel()
        cols = np.tile(rdofs, (1, rdofs.shape[1])).ravel()
        return sp.coo_matrix((vals.ravel(), (rows, cols)), shape=(n, n)).tocsr()

    S = rng.standard_normal((ne, 6, 6))
    ref = coo(S, tri6, nn)[keep][:, keep]
    assert abs(pat.scalar(S) - ref).max() < 1e-14
    V = rng.standard_normal((2, 2, ne, 6, 6))
    full = np.einsum("cdeij->eicjd", V).reshape(ne, 12, 12)
    dofs = np.stack([2 * tri6, 2 * tri6 + 1], axis=2).reshape(ne, -1)
    kd = np.stack([2 * keep, 2 * keep + 1], axis=1).ravel()
    ref = coo(full, dofs, 2 * nn)[kd][:, kd]
    assert abs(pat.vector(lambda c, d: V[c, d]) - ref).max() < 1e-14
    diag = np.zeros((2, 2, ne, 6, 6))
    diag[0, 0] = diag[1, 1] = S
    ref = coo(np.einsum("cdeij->eicjd", diag).reshape(ne, 12, 12), dofs, 2 * nn)[kd][:, kd]
    got = pat.vector_diagonal(S)
    assert abs(got - ref).max() < 1e-14
    assert got.nnz == 2 * pat.nnz                 # no entries between the components


def test_unique_inverse_matches_numpy():
    from fincli.fem.elements import unique_inverse

    rng = np.random.default_rng(2)
    for keys in (rng.integers(0, 1000, 5000), rng.integers(0, 2 ** 60, 300), np.array([7, 7, 7])):
        u, inv = unique_inverse(keys)
        u_ref, inv_ref = np.unique(keys, return_inverse=True)
        np.testing.assert_array_equal(u, u_ref)
        np.testing.assert_array_equal(inv, inv_ref.ravel())


def test_frame_loads_are_the_mass_moments_of_the_fin(fin_free):
    """Summed over the nodes, the loads of the unit fields are the fin's mass and its first
    moments about the pivot (rectangular plies: closed form)."""
    s = fin_free
    case = s.case
    rho = case.materials["ply"].density
    (x0, y0), (xO, yO) = case.fin.root, case.fin.pivot
    mass = mx = my = 0.0
    y = y0
    for p in case.fin.layers:
        m = rho * p.length * p.thickness
        mass, mx, my = mass + m, mx + m * (x0 + p.length / 2 - xO), my + m * (y + p.thickness / 2 - yO)
        y += p.thickness
    f = s.fs_basis.reshape(4, -1, 2).sum(axis=1)     # clamp=False: every node is free
    np.testing.assert_allclose(f[0], [mass, 0.0], atol=1e-12 * mass)
    np.testing.assert_allclose(f[1], [0.0, mass], atol=1e-12 * mass)
    np.testing.assert_allclose(f[2], [my, -mx], rtol=1e-10, atol=1e-12 * abs(mx))
    np.testing.assert_allclose(f[3], [mx, my], rtol=1e-10, atol=1e-12 * abs(mx))
