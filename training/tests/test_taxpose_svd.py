import numpy as np
import pytest
import torch

import pytax
from taxpolicy.data import axis_angle_matrix
from taxpolicy.model.svd import apply_pose, invert_pose, two_way_svd, weighted_procrustes


def _problem(seed, na=40, nb=30):
    rng = np.random.default_rng(seed)
    return (
        rng.normal(size=(na, 3)),
        0.3 * rng.normal(size=(na, 3)),
        rng.uniform(0.05, 1.0, na),
        rng.normal(size=(nb, 3)),
        0.3 * rng.normal(size=(nb, 3)),
        rng.uniform(0.05, 1.0, nb),
    )


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_two_way_svd_matches_pytax(seed):
    args = _problem(seed)
    expected = pytax.two_way_procrustes(*args)
    got = two_way_svd(*[torch.from_numpy(a) for a in args]).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-8)
    # batched call gives the same pose per element
    batch = [torch.from_numpy(np.stack([a, a])) for a in args]
    np.testing.assert_allclose(two_way_svd(*batch)[1].numpy(), expected, atol=1e-8)


@pytest.mark.parametrize("seed", [0, 1])
def test_weighted_procrustes_matches_pytax(seed):
    x, f, w, *_ = _problem(seed)
    dst = x @ axis_angle_matrix(np.array([1.0, 2.0, 3.0]), 2.0).T + 0.5 + f * 0.1
    expected = pytax.procrustes(x, dst, w)
    got = weighted_procrustes(torch.from_numpy(x), torch.from_numpy(dst), torch.from_numpy(w)).numpy()
    np.testing.assert_allclose(got, expected, atol=1e-8)


def test_two_way_svd_is_differentiable():
    rng = np.random.default_rng(3)
    args = [torch.from_numpy(a).requires_grad_(True) for a in _problem(3, na=6, nb=5)]
    rng.normal()

    def fn(*a):
        return two_way_svd(*a)[:3, :]

    assert torch.autograd.gradcheck(fn, args, eps=1e-6, atol=1e-5)


def _rigid(seed):
    rng = np.random.default_rng(seed)
    g = np.eye(4)
    g[:3, :3] = axis_angle_matrix(rng.normal(size=3), rng.uniform(0.3, 3.0))
    g[:3, 3] = rng.normal(size=3)
    return torch.from_numpy(g)


def test_svd_stage_is_equivariant():
    x, f, wa, y, g, wb = (torch.from_numpy(a) for a in _problem(5))
    t_hat = two_way_svd(x, f, wa, y, g, wb)
    G = _rigid(7)
    R = G[:3, :3]
    # points transform by G, flows (displacements) rotate with R
    t_new = two_way_svd(
        apply_pose(G[None], x[None])[0], f @ R.T, wa, apply_pose(G[None], y[None])[0], g @ R.T, wb
    )
    expected = G @ t_hat @ invert_pose(G[None])[0]
    torch.testing.assert_close(t_new, expected, atol=1e-9, rtol=0)
    # a perturbed (wrong) conjugation is detected
    assert not torch.allclose(t_new, G @ t_hat, atol=1e-6)


def test_exact_flows_recover_the_transform():
    x, _, wa, y, _, wb = (torch.from_numpy(a) for a in _problem(9))
    T = _rigid(11)
    f = apply_pose(T[None], x[None])[0] - x
    g = apply_pose(invert_pose(T[None]), y[None])[0] - y
    torch.testing.assert_close(two_way_svd(x, f, wa, y, g, wb), T, atol=1e-10, rtol=0)
