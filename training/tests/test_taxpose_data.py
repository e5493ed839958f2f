import os

import numpy as np
import pytest
import torch
from _fake_demos import placeholder_demos

from taxpolicy.clouds import downsample_indices
from taxpolicy.config import DataConfig, get_config
from taxpolicy.data import (
    KeyframeDataset,
    UnusableDemo,
    augment_sample,
    load_demos,
    phase_sample_weights,
    preprocess_samples,
    split_by_demo,
    transform_points,
)
from taxpolicy.synthetic import synthetic_samples


def test_two_stage_sampling_sizes_and_padding():
    rng = np.random.default_rng(0)
    cloud = rng.uniform(0, 0.3, (1000, 3))
    cloud[:5] += 5.0  # isolated outliers, far from everything
    idx = downsample_indices(cloud, 64, seed=1)
    assert idx.shape == (64,) and len(np.unique(idx)) == 64
    assert not np.isin(np.arange(5), idx).any()  # removed by the outlier stage
    np.testing.assert_array_equal(idx, downsample_indices(cloud, 64, seed=1))  # seeded
    small = rng.uniform(0, 0.05, (20, 3))
    pad = downsample_indices(small, 64, seed=2)
    assert pad.shape == (64,) and set(pad.tolist()) == set(range(20))  # all kept, padded by repeats


def test_preprocess_shapes():
    cfg = DataConfig(n_points=32)
    arr = preprocess_samples(synthetic_samples(2, seed=1), cfg)
    assert arr["action_points"].shape == (4, 32, 3) and arr["anchor_rgb"].shape == (4, 32, 3)
    assert arr["action_rgb"].max() <= 1.0 and arr["T_star"].shape == (4, 4, 4)
    assert arr["phase_index"].tolist() == [0, 1, 0, 1] and arr["demo"].tolist() == [0, 0, 1, 1]
    train, val = split_by_demo(arr, 0.5)
    assert train["demo"].tolist() == [0, 0] and val["demo"].tolist() == [1, 1]


def test_cache_hit_on_second_load(tmp_path):
    demos = placeholder_demos(tmp_path, 2)
    calls = []

    def reader(path):
        calls.append(path)
        return synthetic_samples(1, seed=len(calls))

    cfg = DataConfig(n_points=32)
    a, hit = load_demos(demos, cfg, tmp_path / "cache", reader=reader)
    assert not hit and len(calls) == 2 and a["demo"].tolist() == [0, 0, 1, 1]
    b, hit = load_demos(demos, cfg, tmp_path / "cache", reader=reader)
    assert hit and len(calls) == 2
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    # other settings or a modified file miss the cache
    _, hit = load_demos(demos, DataConfig(n_points=16), tmp_path / "cache", reader=reader)
    assert not hit
    os.utime(demos / "ep0.mcap", ns=(1, 1))
    _, hit = load_demos(demos, cfg, tmp_path / "cache", reader=reader)
    assert not hit and len(calls) == 6


def test_demos_without_phase_labels_are_left_out(tmp_path):
    demos = placeholder_demos(tmp_path, 3)

    def reader(path):
        if path.name == "ep1.mcap":
            raise UnusableDemo('task "t" has 2 phases but the episode has 1 keyframes [5]')
        return synthetic_samples(1, seed=0)

    with pytest.warns(UserWarning, match=r"(?s)left out 1 of 3 demos.*ep1.mcap"):
        a, _ = load_demos(demos, DataConfig(n_points=32), tmp_path / "cache", reader=reader)
    assert a["demo"].tolist() == [0, 0, 2, 2]

    def nothing_usable(path):
        raise UnusableDemo("no keyframes")

    with pytest.raises(ValueError, match="no usable demos"):
        load_demos(demos, DataConfig(n_points=32), tmp_path / "cache2", reader=nothing_usable)


@pytest.mark.parametrize("kind", ["yaw", "se3"])
def test_augmentation_keeps_target_consistent(kind):
    arr = preprocess_samples(synthetic_samples(1, seed=2), DataConfig(n_points=64))
    raw = {k: v[1] for k, v in arr.items()}
    goal = transform_points(raw["T_star"], raw["action_points"])
    rng = np.random.default_rng(4)
    aug = augment_sample(raw, rng, kind)
    assert not np.allclose(aug["action_points"], raw["action_points"], atol=1e-3)
    # the target maps the augmented action onto the augmented goal (the goal moves with the anchor)
    np.testing.assert_allclose(
        transform_points(aug["T_gt"], aug["action_points"]), transform_points(aug["T1"], goal), atol=1e-5
    )
    np.testing.assert_allclose(aug["T_gt"] @ aug["T_action"], aug["T_next"], atol=1e-9)
    if kind == "yaw":  # yaw keeps the z axis
        np.testing.assert_allclose(aug["T0"][:3, 2], [0, 0, 1], atol=1e-12)


def test_start_drift_moves_the_action_of_later_phases_only():
    arr = preprocess_samples(synthetic_samples(1, seed=2), DataConfig(n_points=64))
    first, later = ({k: v[i] for k, v in arr.items()} for i in (0, 1))
    assert int(first["phase_index"]) == 0 and int(later["phase_index"]) == 1
    rng = np.random.default_rng(4)
    kept = augment_sample(first, rng, "start_drift", rot_max=0.26, trans_max=0.03)
    np.testing.assert_array_equal(kept["action_points"], first["action_points"])
    np.testing.assert_array_equal(kept["T_gt"], first["T_star"])
    aug = augment_sample(later, rng, "start_drift", rot_max=0.26, trans_max=0.03)
    # the anchor and the goal stay; the action start moves by a small rigid motion
    np.testing.assert_array_equal(aug["anchor_points"], later["anchor_points"])
    np.testing.assert_allclose(aug["T_next"], later["T_next"], atol=1e-12)
    np.testing.assert_allclose(aug["T_gt"] @ aug["T_action"], later["T_next"], atol=1e-9)
    # Drawn from U(0, rot_max) and U(0, trans_max): the bounds are the sampling ranges, not measured.
    angle = np.degrees(np.arccos(np.clip((np.trace(aug["T0"][:3, :3]) - 1) / 2, -1, 1)))
    moved = np.linalg.norm(aug["action_points"].mean(0) - later["action_points"].mean(0))
    assert 0 < angle <= np.degrees(0.26) + 1e-6 and 0 < moved <= 0.03 + 1e-6


def test_augmentation_limited_to_phases_and_probability():
    arr = preprocess_samples(synthetic_samples(1, seed=2), DataConfig(n_points=64))
    later = {k: v[1] for k, v in arr.items()}
    rng = np.random.default_rng(4)
    other = augment_sample(later, rng, "start_drift", 0.26, 0.03, phases=(2,))
    np.testing.assert_array_equal(other["action_points"], later["action_points"])
    moved = augment_sample(later, rng, "start_drift", 0.26, 0.03, phases=(1,))
    assert not np.array_equal(moved["action_points"], later["action_points"])
    # Listed phases replace start_drift's default of all but the first.
    first = {k: v[0] for k, v in arr.items()}
    at_home = augment_sample(first, rng, "start_drift", 0.26, 0.03, phases=(0,))
    assert not np.array_equal(at_home["action_points"], first["action_points"])
    draws = [augment_sample(later, rng, "start_drift", 0.26, 0.03, prob=0.5) for _ in range(200)]
    n_moved = sum(not np.array_equal(d["action_points"], later["action_points"]) for d in draws)
    # Binomial(200, 0.5): mean 100, sd 7.1; the bounds are 5.6 sd away.
    assert 60 <= n_moved <= 140
    ds = KeyframeDataset(arr, "start_drift", seed=0, prob=0.0)
    np.testing.assert_array_equal(ds[1]["action_points"].numpy(), later["action_points"])
    with pytest.raises(ValueError, match="probability"):
        KeyframeDataset(arr, "start_drift", prob=1.5)


def test_phase_weights_draw_phases_in_proportion():
    phases = np.array([0, 1, 2, 0, 1, 2])
    assert phase_sample_weights(phases, ()) is None
    w = phase_sample_weights(phases, (3.0,))  # phases past the list weigh 1
    assert w.tolist() == [3, 1, 1, 3, 1, 1]
    draws = phases[torch.multinomial(w, 6000, replacement=True, generator=torch.Generator().manual_seed(0))]
    # Phase 0 should be 3 / 5 of the draws: binomial sd 0.0063, the bound is 4.7 sd away.
    assert abs(float((draws == 0).mean()) - 0.6) < 0.03
    with pytest.raises(ValueError, match="weight 0"):
        phase_sample_weights(phases, (0.0, 0.0, 0.0))
    cfg = get_config("cpu")
    cfg.train.phase_weights = (1.0, -1.0)
    with pytest.raises(ValueError, match="phase_weights"):
        cfg.validate()


def test_dataset_batches_are_deterministic():
    arr = preprocess_samples(synthetic_samples(1, seed=3), DataConfig(n_points=32))
    ds = KeyframeDataset(arr, "se3", seed=0)
    a = ds.batch([0, 1, 1], torch.Generator().manual_seed(5))
    b = ds.batch([0, 1, 1], torch.Generator().manual_seed(5))
    torch.testing.assert_close(a["action_points"], b["action_points"])
    assert not torch.allclose(a["action_points"][1], a["action_points"][2])  # fresh draw per item
    assert a["phase_index"].tolist() == [0, 1, 1] and a["T_gt"].dtype == torch.float64
    torch.testing.assert_close(ds[1]["anchor_points"], ds[1]["anchor_points"])
