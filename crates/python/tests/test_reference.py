"""The Python operators equal the Rust ones bit for bit.

The Rust side (examples/reference_csr.rs) builds through the library's API alone: no numpy,
no option parsing, no index conversion. Equal bits on every index and every weight show that
the bindings pass the same inputs and options and hand back the library's arrays unchanged.
"""

import numpy as np
import pytest

import msph


def same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    return a.dtype == b.dtype == np.float64 and np.array_equal(a.view(np.uint64), b.view(np.uint64))


def assert_csr_equal(m, reference, stem):
    assert np.array_equal(m.indptr, reference(f"{stem}_indptr", "<u8"))
    assert np.array_equal(m.indices, reference(f"{stem}_indices", "<u8"))
    assert same_bits(m.data, reference(f"{stem}_data"))


def test_estimated_cloud_is_bitwise_rust(positions, reference):
    c = msph.Cloud(positions)
    assert same_bits(c.volumes, reference("volumes"))
    assert same_bits(c.smoothing_lengths, reference("h"))
    assert same_bits(c.positions, positions)


def test_plain_operators_are_bitwise_rust(positions, reference):
    ops = msph.build_operators(msph.Cloud(positions), ["gradient", "laplacian"])
    assert ops.derivatives == ["dx", "dy", "laplacian"]
    for name, m in ops.matrices().items():
        assert m.shape == (1500, 1500)
        assert m.indices.dtype == np.int32 and m.indptr.dtype == np.int32
        assert_csr_equal(m, reference, f"plain_{name}")


def test_mirror_operators_are_bitwise_rust(positions, reference):
    cloud = msph.Cloud(positions)
    mirrors = [(0, 0.0), (1, 0.0)]
    lap_ops = msph.build_operators(cloud, "laplacian", kernel="quartic", mirrors=mirrors)
    assert lap_ops.n_ghosts > 0
    lap, c = lap_ops.operator("laplacian", ["even", 0.5])
    assert_csr_equal(lap, reference, "mirror_laplacian")
    assert same_bits(c, reference("mirror_laplacian_offset"))
    dx_ops = msph.build_operators(cloud, "dx", kernel="quartic", order=1, mirrors=mirrors)
    dx, c = dx_ops.operator("dx", ["even", 0.5])
    assert_csr_equal(dx, reference, "mirror_dx")
    assert same_bits(c, reference("mirror_dx_offset"))


def test_bad_inputs_raise_the_library_message(positions, reference):
    """Each bad input raises MsphError whose message is the library's, as Rust prints it."""
    expected = (reference.dir / "errors.txt").read_text().splitlines()
    assert len(expected) == 7
    cloud = msph.Cloud(positions)
    p = positions.copy()
    p[3, 1] = np.nan
    attempts = [
        lambda: msph.Cloud(p),
        lambda: msph.Cloud(np.zeros((3, 4)), np.ones(3), np.ones(3)),
        lambda: msph.build_operators(cloud, "laplacian", order=16),
        lambda: msph.build_operators(cloud, "laplacian", order=1),
        lambda: msph.Cloud(positions, np.ones(1499), np.full(1500, 0.1)),
        lambda: msph.Cloud(positions, cloud.volumes, np.where(np.arange(1500) == 7, -1.0, cloud.smoothing_lengths)),
        lambda: msph.build_operators(cloud, "laplacian", mirrors=[(0, 0.5)]),
    ]
    for attempt, message in zip(attempts, expected):
        with pytest.raises(msph.MsphError) as e:
            attempt()
        assert str(e.value) == message
