"""The 2D Poisson problem -Lap u = f on a random cloud in the unit square, with Dirichlet
boundary particles, by the MSPH Laplacian from msph; plotted with matplotlib.

    python examples/poisson_random.py [--n 8000] [--seed 1] [--out poisson_random.png]

The manufactured solution u = exp(x) sin(2y) + x^2 gives f = 3 exp(x) sin(2y) - 2. The cloud:
n uniformly random interior points and equally spaced particles on the four edges, where u is
held at its exact value. Volumes and smoothing lengths are msph's estimates. The unknowns are
the interior values: L_II u_I = -f_I - L_IB u_B, solved by scipy's sparse LU.

On uniformly random clouds about 2 % of the MSPH Laplacian's rows have a positive diagonal
(141 of 8000 here): the system is well posed (the LU's error is the discretisation's,
~5e-4), but ILU(0)-preconditioned BiCGSTAB and GMRES (msph.bicgstab, msph.gmres) stall on it
at this size; they converge on lattices and jittered clouds, and on small random ones.
"""

import argparse
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import scipy.sparse.linalg  # noqa: E402

import msph  # noqa: E402


def exact(x, y):
    return np.exp(x) * np.sin(2.0 * y) + x * x


def rhs(x, y):
    return 3.0 * np.exp(x) * np.sin(2.0 * y) - 2.0


def square_cloud(n: int, seed: int) -> tuple:
    """n random interior points (kept half a spacing off the edges) and the edge particles."""
    rng = np.random.default_rng(seed)
    spacing = 1.0 / np.sqrt(n)
    inner = spacing / 2 + (1.0 - spacing) * rng.random((n, 2))
    m = int(round(1.0 / spacing))
    s = np.linspace(0.0, 1.0, m + 1)[:-1]
    edges = np.concatenate(
        [np.c_[s, 0 * s], np.c_[1 + 0 * s, s], np.c_[1 - s, 1 + 0 * s], np.c_[0 * s, 1 - s]]
    )
    return np.concatenate([inner, edges]), np.arange(n + len(edges)) >= n


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=8000, help="interior particles")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--out", default="poisson_random.png", help="the PNG written")
    args = ap.parse_args()

    p, boundary = square_cloud(args.n, args.seed)
    t0 = time.perf_counter()
    cloud = msph.Cloud(p)
    # The quartic spline: on this cloud its narrower support halves the Gaussian polynomial's
    # error (max 4.7e-4 against 1.2e-2, the latter at a few particles by the edges).
    ops = msph.build_operators(cloud, "laplacian", kernel="quartic")
    lap = ops.matrix("laplacian")
    t_build = time.perf_counter() - t0
    print(ops.summary["text"])

    x, y = p.T
    u = exact(x, y)
    inner = ~boundary
    a = lap[inner][:, inner]
    b = -rhs(x, y)[inner] - lap[inner][:, boundary] @ u[boundary]
    print(f"{int((a.diagonal() > 0).sum())} of {a.shape[0]} unknowns' rows with a positive diagonal")
    t0 = time.perf_counter()
    u_inner = scipy.sparse.linalg.spsolve(a.tocsc(), b)
    t_solve = time.perf_counter() - t0

    sol = u.copy()
    sol[inner] = u_inner
    err = sol - u
    print(
        f"{len(p)} particles ({boundary.sum()} on the boundary): build {t_build:.3f} s, "
        f"sparse LU {t_solve:.3f} s (residual {np.linalg.norm(a @ u_inner - b) / np.linalg.norm(b):.1e}); "
        f"error max {np.abs(err).max():.3e}, RMS {np.sqrt(np.mean(err**2)):.3e}"
    )

    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), constrained_layout=True)
    s0 = axes[0].scatter(x, y, c=sol, s=4, cmap="viridis")
    axes[0].set_title("u, MSPH Laplacian, Dirichlet edges")
    fig.colorbar(s0, ax=axes[0])
    lim = np.abs(err).max()
    s1 = axes[1].scatter(x, y, c=err, s=4, cmap="RdBu_r", vmin=-lim, vmax=lim)
    axes[1].set_title(f"u - exact (max {lim:.2e})")
    fig.colorbar(s1, ax=axes[1])
    for ax in axes:
        ax.set_aspect("equal")
        ax.set_xlabel("x")
        ax.set_ylabel("y")
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
