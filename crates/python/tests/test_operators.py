"""The operators as scipy matrices: shapes, exactness on polynomials, zero-copy views,
targets, summary and reports; and bad inputs raising MsphError, never crashing."""

import numpy as np
import pytest
import scipy.sparse

import msph


@pytest.fixture(scope="module")
def cloud(positions):
    return msph.Cloud(positions)


@pytest.fixture(scope="module")
def ops(cloud):
    return msph.build_operators(cloud, ["gradient", "laplacian"])


def test_quadratics_are_reproduced(cloud, ops):
    """Order 2 reproduces quadratics exactly: the error is round-off, the weights' size
    (~1/h^2 ~ 1e3 here) times the condition of the moment solves, far below 1e-6."""
    x, y = cloud.positions.T
    f = 1.0 + 2.0 * x - 3.0 * y + 0.5 * x * x + x * y - 2.0 * y * y
    assert isinstance(ops.matrix("dx"), scipy.sparse.csr_matrix)
    assert np.abs(ops.matrix("dx") @ f - (2.0 + x + y)).max() < 1e-8
    assert np.abs(ops.matrix("dy") @ f - (-3.0 + x - 4.0 * y)).max() < 1e-8
    assert np.abs(ops.matrix("laplacian") @ f - (1.0 - 4.0)).max() < 1e-6


def test_matrix_is_a_read_only_view_and_copy_is_writeable(ops):
    a, b = ops.matrix("laplacian"), ops.matrix("laplacian")
    # Two views of the same weights: the same memory, not a copy.
    assert a.data.ctypes.data == b.data.ctypes.data
    assert not a.data.flags.writeable
    with pytest.raises(ValueError):
        a.data[0] = 1.0
    # Each matrix has index arrays of its own.
    assert a.indices.ctypes.data != b.indices.ctypes.data
    c = ops.matrix("laplacian", copy=True)
    assert c.data.flags.writeable and c.data.ctypes.data != a.data.ctypes.data
    c.data *= 2.0
    assert np.array_equal(ops.matrix("laplacian").data, a.data)


def test_view_outlives_the_operators(cloud):
    m = msph.build_operators(cloud, "dx").matrix("dx")
    import gc

    gc.collect()
    x = cloud.positions[:, 0]
    assert np.abs(m @ x - 1.0).max() < 1e-8


def test_summary_and_reports(cloud, ops):
    s, r = ops.summary, ops.reports
    assert s["stencils"] == len(ops) == len(cloud) == 1500
    assert set(r) == {
        "neighbours", "order", "condition", "quality", "moment_residual", "growth", "h",
        "poor", "first_moment", "third_moment", "least_squares",
    }
    assert all(len(v) == 1500 for v in r.values())
    assert s["least_squares"] == int(r["least_squares"].sum())
    assert s["enlarged"] == int((r["growth"] > 1.0).sum())
    assert s["mean_neighbours"] == pytest.approx(r["neighbours"].mean(), rel=1e-12)
    assert s["worst_quality"] == (r["quality"].max(), int(r["quality"].argmax()))
    assert np.array_equal(r["order"], np.full(1500, 2))
    assert "stencils" in s["text"] and "TruncationFit" in s["system"]


def test_targets_give_rectangular_operators(cloud):
    t = np.array([[0.5, 0.5], [0.25, 0.75], [0.9, 0.1]])
    ops = msph.build_operators(cloud, "laplacian", targets=t, target_h=np.full(3, 0.06))
    m = ops.matrix("laplacian")
    assert m.shape == (3, 1500)
    x, y = cloud.positions.T
    assert np.abs(m @ (x * x + 3 * y * y) - 8.0).max() < 1e-6


def test_mirror_operator_with_a_held_value(cloud):
    """With planes x = 0 and y = 0: u = 0.5 + 3 y is even across x = 0 and held at 0.5 on
    y = 0, so its extension to the ghosts is the same linear field and its Laplacian, 0, is
    exact at order 2 (round-off tolerance as above), but only with the offset of the held
    value. With the plane x = 0 alone: x^2 + y^2 + y is even across it, Laplacian 4."""
    ops = msph.build_operators(cloud, "laplacian", mirrors=[(0, 0.0), (1, 0.0)])
    a, c = ops.operator("laplacian", ["even", 0.5])
    x, y = cloud.positions.T
    assert np.abs(c).max() > 1.0
    assert np.abs(a @ (0.5 + 3.0 * y) + c).max() < 1e-6
    one = msph.build_operators(cloud, "laplacian", mirrors=[(0, 0.0)])
    a1, c1 = one.operator("laplacian", ["even"])
    assert not c1.any()
    assert np.abs(a1 @ (x * x + y * y + y) - 4.0).max() < 1e-6
    assert ops.raw("laplacian").shape == (1500, 1500 + ops.n_ghosts)
    src, plane = ops.ghosts()
    assert len(src) == ops.n_ghosts and set(np.unique(plane)) <= {0, 1}
    with pytest.raises(msph.MsphError, match="parities"):
        ops.matrix("laplacian")


def test_one_and_three_dimensions():
    x = np.linspace(0.0, 1.0, 41)[:, None]
    ops = msph.build_operators(msph.Cloud(x), ["dx", "laplacian"])
    f = 1.0 + 2.0 * x[:, 0] + 3.0 * x[:, 0] ** 2
    assert np.abs(ops.matrix("laplacian") @ f - 6.0).max() < 1e-8
    p = np.random.default_rng(3).random((3000, 3))
    ops3 = msph.build_operators(msph.Cloud(p), "laplacian", kernel="quartic")
    assert ops3.dim == 3
    assert np.abs(ops3.matrix("laplacian") @ (p * p).sum(axis=1) - 6.0).max() < 1e-6


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda p: msph.Cloud(p[:, 0]), "expected an array of shape (n, D)"),
        (lambda p: msph.Cloud(p[None]), "expected an array of shape (n, D)"),
        (lambda p: msph.Cloud("abc"), "positions"),
        (lambda p: msph.Cloud(p, np.ones((1500, 1))), "volumes: expected"),
        (lambda p: msph.Cloud(np.zeros((10, 2))), "particles 0 and 1 coincide"),
        (lambda p: msph.build_operators(msph.Cloud(np.r_[p, p[4:5]]), "dx"), "particles 4 and 1500 coincide"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dz"), "axis 2 does not exist in 2 dimensions"),
        (lambda p: msph.build_operators(msph.Cloud(p), "curl"), "unknown derivative"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", kernel="tophat"), "unknown kernel"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", order=-1), "Taylor order"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", moment_system="lsq"), "moment system"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", mirrors=[(5, 0.0)]), "axis 5"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", targets=p[:3]), "go together"),
        (lambda p: msph.build_operators(msph.Cloud(p), "dx", quality_limit=0.5), "quality limit"),
    ],
)
def test_bad_inputs_raise_msph_error(positions, make, message):
    with pytest.raises(msph.MsphError) as e:
        make(positions)
    assert message in str(e.value)


def test_bad_parity_and_unbuilt_output(cloud):
    ops = msph.build_operators(cloud, "laplacian", mirrors=[(0, 0.0)])
    with pytest.raises(msph.MsphError, match="parities"):
        ops.operator("laplacian", [])
    with pytest.raises(msph.MsphError, match="parity"):
        ops.operator("laplacian", ["sideways"])
    with pytest.raises(msph.MsphError, match="not requested"):
        ops.operator("dx", ["even"])
