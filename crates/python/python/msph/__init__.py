"""Meshless differential operators by the MSPH method, as ``scipy.sparse`` matrices.

The modified smoothed-particle hydrodynamics (MSPH) method of Zhang and Batra builds, at every
particle of a scattered cloud, the weights that estimate a field's derivatives from its values
at the neighbours by solving a small moment system. ``msph`` builds these operators in Rust
(in parallel, with the interpreter released) and returns them as
``scipy.sparse.csr_matrix``: applying an operator to a field ``f`` is ``A @ f``.

>>> import numpy as np, msph
>>> rng = np.random.default_rng(1)
>>> cloud = msph.Cloud(rng.random((2000, 2)))       # volumes and h estimated
>>> ops = msph.build_operators(cloud, ["gradient", "laplacian"])
>>> lap = ops.matrix("laplacian")                   # scipy.sparse.csr_matrix
>>> x, y = cloud.positions.T
>>> bool(np.allclose(lap @ (x * x + y * y), 4.0, atol=1e-6))
True

Every error of the library (bad input, a stencil that cannot be built, a solve that does not
converge) is raised as :class:`MsphError` with the library's message, which names the particle,
the value and the fix.
"""

from __future__ import annotations

from typing import Any, Dict, Iterable, Optional, Sequence, Tuple, Union

import numpy as np
import scipy.sparse

from . import _msph
from ._msph import MsphError

__all__ = [
    "MsphError",
    "Cloud",
    "Operators",
    "build_operators",
    "bicgstab",
    "gmres",
    "__version__",
]

__version__: str = _msph.__version__

ArrayLike = Any
Parity = Union[str, float]


def _float_array(x: ArrayLike, what: str, ndim: int, shape_text: str) -> np.ndarray:
    """``x`` as a C-contiguous float64 array of ``ndim`` dimensions, else ``MsphError``."""
    try:
        a = np.asarray(x, dtype=np.float64)
    except (TypeError, ValueError) as e:
        raise MsphError(f"{what}: not an array of numbers ({e})") from None
    if a.ndim != ndim:
        raise MsphError(
            f"{what}: expected an array of shape {shape_text}, found shape {a.shape}"
            + ("; for a 1D cloud give x[:, None]" if what == "positions" and a.ndim == 1 else "")
        )
    return np.ascontiguousarray(a)


class Cloud:
    """A cloud of particles in 1, 2 or 3 dimensions.

    Parameters
    ----------
    positions : array_like, shape (n, D), D = 1, 2 or 3
        The particles' coordinates.
    volumes : array_like, shape (n,), optional
        The volumes ``m/rho`` of the particles. Without them, the library's estimates: the
        Voronoi cells of the line in 1D; in 2D and 3D the k-nearest-neighbour density estimate
        (``V_i = omega_D d_k(i)^D / k`` with k = 12 in 2D, 24 in 3D).
    smoothing_lengths : array_like, shape (n,), optional
        The smoothing lengths ``h``. Without them, the library's rules: ``h = 1.5 Delta`` in
        1D (the larger distance to the two adjacent particles), ``h = c d_2D`` in 2D (c = 1.3)
        and 3D (c = 1.0), ``d_2D`` the distance to the 2D-th nearest other particle.

    Raises
    ------
    MsphError
        A position that is not finite, a volume or h that is not a positive finite number
        (naming the particle), arrays of the wrong shape or length, coincident particles.
    """

    def __init__(
        self,
        positions: ArrayLike,
        volumes: Optional[ArrayLike] = None,
        smoothing_lengths: Optional[ArrayLike] = None,
    ) -> None:
        p = _float_array(positions, "positions", 2, "(n, D)")
        v = None if volumes is None else _float_array(volumes, "volumes", 1, "(n,)")
        h = (
            None
            if smoothing_lengths is None
            else _float_array(smoothing_lengths, "smoothing_lengths", 1, "(n,)")
        )
        self._native = _msph.Cloud(p, v, h)

    @property
    def dim(self) -> int:
        """The dimension D."""
        return self._native.dim

    def __len__(self) -> int:
        return len(self._native)

    @property
    def positions(self) -> np.ndarray:
        """The positions, shape (n, D) (a copy)."""
        return self._native.positions

    @property
    def volumes(self) -> np.ndarray:
        """The volumes ``m/rho``, shape (n,) (a copy)."""
        return self._native.volumes

    @property
    def smoothing_lengths(self) -> np.ndarray:
        """The smoothing lengths, shape (n,) (a copy)."""
        return self._native.smoothing_lengths

    def __repr__(self) -> str:
        return repr(self._native)


def _csr(parts: Tuple[np.ndarray, np.ndarray, np.ndarray, Tuple[int, int]]) -> scipy.sparse.csr_matrix:
    """A ``csr_matrix`` on the arrays themselves (no copy: their dtypes are scipy's own)."""
    data, indices, indptr, shape = parts
    m = scipy.sparse.csr_matrix((data, indices, indptr), shape=shape, copy=False)
    # The library's rows are sorted and free of duplicates.
    m.has_sorted_indices = True
    m.has_canonical_format = True
    return m


class Operators:
    """The operators of one build (see :func:`build_operators`).

    Rows are the particles, or the target points of the build; columns the particles (the
    sources). Output names: ``value``, ``dx``, ``dy``, ``dz``, ``dxx``, ``dxy``, ``dxz``,
    ``dyy``, ``dyz``, ``dzz``, ``laplacian``.
    """

    def __init__(self, native: "_msph.Operators") -> None:
        self._native = native

    @property
    def dim(self) -> int:
        """The dimension."""
        return self._native.dim

    def __len__(self) -> int:
        """The number of rows (particles, or target points)."""
        return len(self._native)

    @property
    def n_sources(self) -> int:
        """The number of sources (particles): the operators' columns."""
        return self._native.n_sources

    @property
    def order(self) -> int:
        """The Taylor order requested (0 SPH, 1 CSPM, 2 MSPH)."""
        return self._native.order

    @property
    def derivatives(self) -> list:
        """The names of the outputs built."""
        return self._native.derivatives

    @property
    def n_ghosts(self) -> int:
        """The number of ghost particles (mirror images across the mirror planes)."""
        return self._native.n_ghosts

    def matrix(self, name: str, copy: bool = False) -> scipy.sparse.csr_matrix:
        """The weight matrix of output ``name`` (a build without mirror planes).

        With ``copy=False`` its ``data`` is a read-only view of the build's weights (no copy;
        the indices are the matrix's own); ``copy=True`` gives a writeable copy.

        Raises ``MsphError`` for an output not built, or a build with mirror planes (use
        :meth:`operator` with one parity per plane).
        """
        m = _csr(self._native.matrix_parts(name))
        return m.copy() if copy else m

    def matrices(self, copy: bool = False) -> Dict[str, scipy.sparse.csr_matrix]:
        """Every output's matrix, by name (see :meth:`matrix`)."""
        return {d: self.matrix(d, copy) for d in self.derivatives}

    def operator(
        self, name: str, parities: Sequence[Parity]
    ) -> Tuple[scipy.sparse.csr_matrix, np.ndarray]:
        """The operator of output ``name`` for a field of the given parities, one per mirror
        plane: ``"even"`` (symmetric: zero normal derivative on the plane), ``"odd"``
        (antisymmetric: zero on the plane) or a number ``b`` (held at ``b`` on the plane).

        Returns ``(A, c)``: the estimate of the output is ``A @ f + c`` (``c`` is zero unless
        a field is held at a nonzero value). ``A`` is writeable and its own.
        """
        parts, offset = self._native.operator_parts(name, list(parities))
        return _csr(parts), offset

    def raw(self, name: str) -> scipy.sparse.csr_matrix:
        """The raw weights of output ``name`` over the extended cloud: the particles' columns,
        then one column per ghost (see :meth:`ghosts`)."""
        return _csr(self._native.raw_parts(name))

    def ghosts(self) -> Tuple[np.ndarray, np.ndarray]:
        """The ghosts in column order after the particles: (source particle, mirror plane)."""
        return self._native.ghosts()

    @property
    def summary(self) -> Dict[str, Any]:
        """The counts of the build a user must not miss: ``stencils``, ``enlarged``,
        ``fell_back``, ``poor``, ``least_squares``, ``unfitted``, ``system``,
        ``worst_quality``, ``worst_condition``, ``max_growth`` (each ``(value, row)``),
        ``mean_neighbours``, ``search_seconds``, ``solve_seconds``, and ``text``, the
        library's one-paragraph account."""
        return self._native.summary()

    @property
    def reports(self) -> Dict[str, np.ndarray]:
        """What the build found at each row, as arrays: ``neighbours``, ``order``,
        ``condition``, ``quality``, ``moment_residual``, ``growth``, ``h``, ``poor``,
        ``first_moment``, ``third_moment``, ``least_squares``."""
        return self._native.reports()

    def __repr__(self) -> str:
        return repr(self._native)


def build_operators(
    cloud: Cloud,
    derivatives: Union[str, Iterable[str]],
    *,
    kernel: str = "gaussian",
    order: int = 2,
    moment_system: Union[None, str, Tuple[Any, ...]] = None,
    mirrors: Iterable[Tuple[int, float]] = (),
    targets: Optional[ArrayLike] = None,
    target_h: Optional[ArrayLike] = None,
    support_rule: Union[None, str, Tuple[Any, ...]] = None,
    adaptive: Union[bool, None, Tuple[float, float]] = True,
    pair_smoothing: str = "gather",
    ill_conditioned: str = "error",
    poor_quality: Optional[str] = None,
    condition_limit: float = 1e10,
    quality_limit: float = 10.0,
    threads: Optional[int] = None,
) -> Operators:
    """Builds the MSPH operators of a cloud.

    Parameters
    ----------
    cloud : Cloud
    derivatives : str or iterable of str
        The outputs: ``value``, ``dx``, ``dy``, ``dz``, ``dxx``, ``dxy``, ... ``dzz``,
        ``laplacian``, and ``gradient`` (the D first derivatives).
    kernel : str
        ``gaussian`` (the Gaussian polynomial), ``exponential``, ``quartic`` or ``cubic``.
    order : int
        The Taylor order: 0 (SPH), 1 (CSPM), 2 (MSPH).
    moment_system : str or tuple, optional
        ``"kernel"`` (the paper's Eq. 2.5), ``"least_squares"``, ``"boundary_fit"`` or
        ``("boundary_fit", first_moment)``, ``"truncation_fit"`` or
        ``("truncation_fit", first_moment, third_moment, layer)``; default: the dimension's
        (Eq. 2.5 in 1D, the truncation fit in 2D and 3D).
    mirrors : iterable of (axis, position)
        Mirror planes ``x_axis = position`` bounding the cloud; the operators of a build with
        planes are taken with one parity per plane (:meth:`Operators.operator`).
    targets, target_h : array_like, shapes (m, D) and (m,), optional
        Build the operators at these points (with these smoothing lengths) from the
        particles: ``m x n`` matrices.
    support_rule : str or tuple, optional
        ``"given"``, ``("radius", r)``, ``("spacing_1d", c)``, ``("neighbour_count", k,
        margin)``, ``("at_least", k, margin)``; default: the h given in 1D, at least 1.5 times
        the moment system's unknowns as neighbours in 2D and 3D.
    adaptive : bool or (growth, max_growth)
        Enlarge failing stencils' h by ``growth`` up to ``max_growth`` (``True``: the
        dimension's default, off in 1D, (1.25, 2) in 2D and 3D; ``False``: off).
    pair_smoothing : str
        ``gather`` (h_i), ``scatter`` (h_j) or ``mean``.
    ill_conditioned : str
        ``error`` or ``fall_back`` (to a lower order where it can estimate the output).
    poor_quality : str, optional
        ``report`` or ``error`` (default: report in 1D, error in 2D and 3D).
    condition_limit, quality_limit : float
        The largest condition estimate and stencil quality accepted.
    threads : int, optional
        Build on a pool of this many threads (default: all cores).

    Raises
    ------
    MsphError
        With the library's message: an unserved order, an unknown name, a stencil that
        cannot be built (naming it), a mirror plane inside the cloud.
    """
    if not isinstance(cloud, Cloud):
        raise MsphError(f"cloud: expected an msph.Cloud, found {type(cloud).__name__}")
    names = [derivatives] if isinstance(derivatives, str) else list(derivatives)
    t = th = None
    if targets is not None:
        t = _float_array(targets, "targets", 2, "(m, D)")
    if target_h is not None:
        th = _float_array(target_h, "target_h", 1, "(m,)")
    if isinstance(order, bool) or not isinstance(order, (int, np.integer)) or order < 0:
        raise MsphError(f"order = {order!r}: the Taylor order must be a non-negative integer")
    native = _msph.build(
        cloud._native,
        names,
        kernel=kernel,
        order=int(order),
        moment_system=moment_system,
        mirrors=[(int(a), float(p)) for a, p in mirrors],
        targets=t,
        target_h=th,
        support_rule=support_rule,
        adaptive=adaptive,
        pair_smoothing=pair_smoothing,
        ill_conditioned=ill_conditioned,
        poor_quality=poor_quality,
        condition_limit=float(condition_limit),
        quality_limit=float(quality_limit),
        threads=threads,
    )
    return Operators(native)


def _krylov(
    method: str,
    A: Any,
    b: ArrayLike,
    x0: Optional[ArrayLike],
    preconditioner: str,
    rtol: float,
    atol: float,
    max_iter: int,
    restart: int,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    A = scipy.sparse.csr_matrix(A)
    if not A.has_canonical_format:
        A = A.copy()
        A.sum_duplicates()
    bb = _float_array(b, "b", 1, "(n,)")
    x = np.zeros(A.shape[0]) if x0 is None else _float_array(x0, "x0", 1, "(n,)")
    return _msph.solve(
        method,
        np.ascontiguousarray(A.indptr, dtype=np.int64),
        np.ascontiguousarray(A.indices, dtype=np.int64),
        np.ascontiguousarray(A.data, dtype=np.float64),
        A.shape,
        bb,
        x,
        preconditioner=preconditioner,
        rtol=float(rtol),
        atol=float(atol),
        max_iter=int(max_iter),
        restart=int(restart),
    )


def bicgstab(
    A: Any,
    b: ArrayLike,
    x0: Optional[ArrayLike] = None,
    *,
    preconditioner: str = "jacobi",
    rtol: float = 1e-10,
    atol: float = 0.0,
    max_iter: int = 10_000,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Solves ``A x = b`` by right-preconditioned BiCGSTAB (van der Vorst 1992).

    ``A`` is any square sparse matrix scipy can turn into CSR (the MSPH operators are not
    symmetric, so conjugate gradients does not apply); ``preconditioner`` is ``jacobi``,
    ``ilu0`` or ``none``. Converged when ``||b - A x|| <= max(rtol ||b||, atol)``, the true
    residual.

    Returns ``(x, stats)``, ``stats`` a dict: ``iterations``, ``matvecs``,
    ``preconditioner_applications``, ``residual_norm``, ``rhs_norm``, ``restarts``.

    Raises ``MsphError`` with the library's message: shapes that do not match, a zero pivot,
    a breakdown, no convergence within ``max_iter``.
    """
    return _krylov("bicgstab", A, b, x0, preconditioner, rtol, atol, max_iter, 50)


def gmres(
    A: Any,
    b: ArrayLike,
    x0: Optional[ArrayLike] = None,
    *,
    preconditioner: str = "jacobi",
    rtol: float = 1e-10,
    atol: float = 0.0,
    max_iter: int = 10_000,
    restart: int = 50,
) -> Tuple[np.ndarray, Dict[str, Any]]:
    """Solves ``A x = b`` by right-preconditioned restarted GMRES(``restart``) (Saad and
    Schultz 1986); as :func:`bicgstab` otherwise (``max_iter`` counts inner iterations)."""
    return _krylov("gmres", A, b, x0, preconditioner, rtol, atol, max_iter, restart)
