"""pytax geometry bindings against numpy references and on bad input."""

import numpy as np
import pytest
from numpy_core_ops import procrustes as numpy_procrustes  # benchmarks/, on pytest's pythonpath

import pytax


def random_rotation(rng):
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_procrustes_matches_numpy_on_noisy_weighted_input(dtype):
    rng = np.random.default_rng(0)
    for _ in range(20):
        src = rng.normal(size=(64, 3))
        dst = src @ random_rotation(rng).T + rng.normal(size=3) + rng.normal(0, 0.05, (64, 3))
        w = rng.uniform(0, 1, 64)
        got = pytax.procrustes(src.astype(dtype), dst.astype(dtype), w.astype(dtype))
        want = numpy_procrustes(src.astype(dtype).astype(np.float64), dst.astype(dtype).astype(np.float64), w)
        assert got.shape == (4, 4) and got.dtype == np.float64
        np.testing.assert_allclose(got, want, atol=1e-5 if dtype == np.float32 else 1e-10)
        assert np.linalg.det(got[:3, :3]) == pytest.approx(1.0)


def test_procrustes_batch_matches_single():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(8, 32, 3))
    dst = src + rng.normal(size=(8, 1, 3))
    w = rng.uniform(0.1, 1, (8, 32))
    out = pytax.procrustes_batch(src, dst, w)
    assert out.shape == (8, 4, 4)
    for i in range(8):
        np.testing.assert_allclose(out[i], pytax.procrustes(src[i], dst[i], w[i]), atol=1e-12)
    with pytest.raises(ValueError, match="problem 0"):
        pytax.procrustes_batch(np.zeros((2, 5, 3)), np.zeros((2, 5, 3)))
    # Strided, reversed and float32 views are read as the arrays they show, not as their buffers.
    strided = pytax.procrustes_batch(src[::2], dst[::2], w[::2])
    np.testing.assert_array_equal(strided, out[::2])
    rev = pytax.procrustes_batch(src[:, ::-1], dst[:, ::-1], w[:, ::-1])
    np.testing.assert_allclose(rev, out, atol=1e-12)
    f32 = pytax.procrustes_batch(src.astype(np.float32), dst.astype(np.float32), w)
    # Only the inputs' rounding to float32 differs: measured 2.2e-8 (reversed order: 1.1e-15).
    np.testing.assert_allclose(f32, out, atol=1e-5)
    with pytest.raises(ValueError, match="weights must have shape"):
        pytax.procrustes_batch(src, dst, w[:, :5])
    # All-float32 inputs are read as they are, and give the poses of the same values in float64.
    s32, d32, w32 = (a.astype(np.float32) for a in (src, dst, w))
    wide = [a.astype(np.float64) for a in (s32, d32, w32)]
    np.testing.assert_array_equal(pytax.procrustes_batch(s32, d32, w32), pytax.procrustes_batch(*wide))
    np.testing.assert_array_equal(pytax.procrustes_batch(s32, d32), pytax.procrustes_batch(*wide[:2]))
    with pytest.raises(ValueError, match="argument 'weights'"):
        pytax.procrustes_batch(s32, d32, "heavy")


@pytest.mark.parametrize(
    "src, dst, w, match",
    [
        (np.zeros((5, 2)), np.zeros((5, 2)), None, r"\(N, 3\)"),
        (np.eye(3), np.eye(3)[:2], None, "length mismatch"),
        (np.array([[np.nan, 0, 0], [1, 0, 0], [0, 1, 0]]), np.eye(3), None, "non-finite"),
        (np.eye(3), np.eye(3), np.zeros(3), "degenerate"),
        (np.eye(3)[:2], np.eye(3)[:2], None, "at least 3"),
        (np.outer(np.arange(5), [1, 2, 3]), np.outer(np.arange(5), [1, 2, 3]), None, "collinear"),
    ],
)
def test_procrustes_bad_input_raises_value_error(src, dst, w, match):
    with pytest.raises(ValueError, match=match):
        pytax.procrustes(src, dst, w)


def test_two_way_procrustes_recovers_exact_flow():
    rng = np.random.default_rng(2)
    t = np.eye(4)
    t[:3, :3], t[:3, 3] = random_rotation(rng), [0.1, 0.2, -0.1]
    x, y = rng.normal(size=(30, 3)), rng.normal(size=(40, 3))
    f = x @ t[:3, :3].T + t[:3, 3] - x
    tinv = np.linalg.inv(t)
    g = y @ tinv[:3, :3].T + tinv[:3, 3] - y
    got = pytax.two_way_procrustes(x, f, np.ones(30), y, g, np.ones(40))
    np.testing.assert_allclose(got, t, atol=1e-9)


def test_fps_indices_distinct_deterministic_and_errors():
    pts = np.random.default_rng(3).uniform(size=(5000, 3)).astype(np.float32)
    a = pytax.farthest_point_sample(pts, 256, seed=7)
    assert a.dtype == np.int64 and len(np.unique(a)) == 256
    np.testing.assert_array_equal(a, pytax.farthest_point_sample(pts.astype(np.float64), 256, seed=7))
    assert not np.array_equal(a, pytax.farthest_point_sample(pts, 256, seed=8))
    with pytest.raises(ValueError, match="cannot sample"):
        pytax.farthest_point_sample(pts[:10], 11)
    with pytest.raises(ValueError, match="non-finite"):
        pytax.farthest_point_sample(np.full((4, 3), np.nan), 2)
    with pytest.raises(ValueError):
        pytax.farthest_point_sample(np.zeros((4, 4)), 2)


def test_voxel_outliers_knn():
    pts = np.array([[0, 0, 0], [0.001, 0, 0], [0.5, 0.5, 0.5], [5, 5, 5]], dtype=np.float32)
    assert list(pytax.voxel_downsample(pts, 0.1)) == [0, 2, 3]
    assert list(pytax.remove_outliers(pts, 0.1)) == [0, 1]
    nn = pytax.knn(pts, 2)
    assert nn.shape == (4, 2) and list(nn[:, 0]) == [0, 1, 2, 3] and nn[0, 1] == 1
    with pytest.raises(ValueError, match="voxel_size"):
        pytax.voxel_downsample(pts, -1.0)
    with pytest.raises(ValueError):
        pytax.knn(pts, 5)


def test_detect_keyframes_and_bad_variant():
    vel = np.concatenate([np.ones((10, 7)), np.zeros((3, 7))])
    assert pytax.detect_keyframes(vel, np.ones(13, dtype=bool)) == [10, 12]
    with pytest.raises(ValueError, match="variant"):
        pytax.detect_keyframes(vel, np.ones(13, dtype=bool), variant="nope")
    with pytest.raises(ValueError, match="rows"):
        pytax.detect_keyframes(vel, np.ones(12, dtype=bool))
