"""The library's Krylov solvers on scipy matrices: a Dirichlet Poisson system of the MSPH
Laplacian, its residual checked by scipy (independently of the solver's own report)."""

import numpy as np
import pytest
import scipy.sparse

import msph


@pytest.fixture(scope="module")
def system(positions):
    """-Lap u = f on the random cloud, u held at its exact value on the particles within
    0.05 of the square's edges: the interior block and right-hand side."""
    cloud = msph.Cloud(positions)
    lap = msph.build_operators(cloud, "laplacian").matrix("laplacian")
    x, y = cloud.positions.T
    exact = np.exp(x) * np.sin(2.0 * y)
    f = 3.0 * exact  # -Lap u = -(1 - 4) u
    edge = (np.minimum(x, 1 - x) < 0.05) | (np.minimum(y, 1 - y) < 0.05)
    inner = ~edge
    # L u = -f  =>  L_II u_I = -f_I - L_IB u_B
    a = lap[inner][:, inner]
    b = -f[inner] - lap[inner][:, edge] @ exact[edge]
    return a, b, exact[inner]


@pytest.mark.parametrize("solver", [msph.bicgstab, msph.gmres])
@pytest.mark.parametrize("pre", ["jacobi", "ilu0", "none"])
def test_converges_to_the_true_residual(system, solver, pre):
    a, b, exact = system
    x, stats = solver(a, b, preconditioner=pre, rtol=1e-10)
    # The solver's residual is computed afresh; scipy's mat-vec sums in another order, so
    # the two agree to round-off (1e-13 of ||b|| here), well inside the 10 % margin.
    assert stats["residual_norm"] <= 1e-10 * stats["rhs_norm"]
    assert np.linalg.norm(b - a @ x) <= 1.1e-10 * np.linalg.norm(b)
    assert stats["iterations"] > 0 and stats["rhs_norm"] == pytest.approx(np.linalg.norm(b))
    # The discretisation error of the order-2 operators at this resolution (~1e-3 of |u|).
    assert np.abs(x - exact).max() < 2e-2


def test_coo_and_duplicates_are_accepted(system):
    a, b, _ = system
    coo = a.tocoo()
    # Each entry split in two halves: duplicates that scipy sums before the solve.
    half = scipy.sparse.coo_matrix(
        (np.concatenate([coo.data / 2, coo.data / 2]),
         (np.concatenate([coo.row, coo.row]), np.concatenate([coo.col, coo.col]))),
        shape=a.shape,
    )
    x1, _ = msph.bicgstab(a, b)
    x2, _ = msph.bicgstab(half, b)
    assert np.abs(x1 - x2).max() < 1e-8 * np.abs(x1).max()


def test_solver_errors_carry_the_library_message(system):
    a, b, _ = system
    with pytest.raises(msph.MsphError, match="right-hand side: expected length"):
        msph.bicgstab(a, b[:-1])
    with pytest.raises(msph.MsphError, match="must be square"):
        msph.gmres(a[:, :-1], b)
    with pytest.raises(msph.MsphError, match="not converged after 2 iterations"):
        msph.bicgstab(a, b, preconditioner="none", max_iter=2)
    with pytest.raises(msph.MsphError, match="unknown preconditioner"):
        msph.bicgstab(a, b, preconditioner="amg")
    no_diag = scipy.sparse.csr_matrix(np.array([[0.0, 1.0], [1.0, 0.0]]))
    with pytest.raises(msph.MsphError, match="no stored diagonal"):
        msph.bicgstab(no_diag, np.ones(2))
