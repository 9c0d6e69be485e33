"""The library's Krylov solvers on scipy matrices: a Dirichlet Poisson system of the MSPH
Laplacian, its residual checked by scipy (independently of the solver's own report)."""

import numpy as np
import pytest
import scipy.sparse

import msph


def dirichlet(p, edge, kernel="quartic"):
    """-Lap u = f for u = exp(x) sin(2y), u held at its exact value on the ``edge``
    particles: the interior block, its right-hand side and the exact interior values."""
    cloud = msph.Cloud(p)
    lap = msph.build_operators(cloud, "laplacian", kernel=kernel).matrix("laplacian")
    x, y = cloud.positions.T
    exact = np.exp(x) * np.sin(2.0 * y)
    f = 3.0 * exact  # -Lap u = -(1 - 4) u
    inner = ~edge(x, y)
    # L u = -f  =>  L_II u_I = -f_I - L_IB u_B
    a = lap[inner][:, inner]
    b = -f[inner] - lap[inner][:, ~inner] @ exact[~inner]
    return a, b, exact[inner]


@pytest.fixture(scope="module")
def system(positions):
    """The random cloud, u held on the particles within 0.05 of the square's edges. Some of
    its rows have a positive diagonal (37 of 1290), so Jacobi scaling does not converge on
    it (nor does scipy's GMRES with it); ILU(0) does."""
    return dirichlet(positions, lambda x, y: (np.minimum(x, 1 - x) < 0.05) | (np.minimum(y, 1 - y) < 0.05))


@pytest.fixture(scope="module")
def lattice_system():
    """A 31 x 31 lattice, u held on its edges: every diagonal negative, Jacobi converges."""
    g = np.linspace(0.0, 1.0, 31)
    p = np.stack(np.meshgrid(g, g), axis=-1).reshape(-1, 2)
    return dirichlet(p, lambda x, y: (np.minimum(x, 1 - x) < 1e-9) | (np.minimum(y, 1 - y) < 1e-9))


def check_solution(a, b, exact, x, stats, error):
    # The solver's residual is computed afresh; scipy's mat-vec sums in another order, so
    # the two agree to round-off (1e-13 of ||b|| here), well inside the 10 % margin.
    assert stats["residual_norm"] <= 1e-10 * stats["rhs_norm"]
    assert np.linalg.norm(b - a @ x) <= 1.1e-10 * np.linalg.norm(b)
    assert stats["iterations"] > 0 and stats["rhs_norm"] == pytest.approx(np.linalg.norm(b))
    # The discretisation error of the order-2 operators at this resolution.
    assert np.abs(x - exact).max() < error


@pytest.mark.parametrize(
    "solver, pre", [(msph.bicgstab, "ilu0"), (msph.gmres, "ilu0"), (msph.bicgstab, "none")]
)
def test_random_cloud_converges_to_the_true_residual(system, solver, pre):
    x, stats = solver(system[0], system[1], preconditioner=pre, rtol=1e-10)
    # Measured: 1.2e-3 (max |u| ~ 2.5).
    check_solution(*system, x, stats, 5e-3)


@pytest.mark.parametrize("solver", [msph.bicgstab, msph.gmres])
def test_lattice_converges_with_jacobi(lattice_system, solver):
    x, stats = solver(lattice_system[0], lattice_system[1], preconditioner="jacobi")
    # Measured: 1.5e-4.
    check_solution(*lattice_system, x, stats, 1e-3)


def test_coo_and_duplicates_are_accepted(system):
    a, b, _ = system
    coo = a.tocoo()
    # Each entry split in two halves: duplicates that scipy sums before the solve.
    half = scipy.sparse.coo_matrix(
        (np.concatenate([coo.data / 2, coo.data / 2]),
         (np.concatenate([coo.row, coo.row]), np.concatenate([coo.col, coo.col]))),
        shape=a.shape,
    )
    x1, _ = msph.bicgstab(a, b, preconditioner="ilu0")
    x2, _ = msph.bicgstab(half, b, preconditioner="ilu0")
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
