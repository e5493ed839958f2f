import numpy as np

import pytax
from taxpolicy.diagnose import diagnose, nearest_object
from taxpolicy.evaluate import eval_seeds

IMG = 32


class Replay:
    """A ``CloudPredictor`` stand-in: the expert's own next poses as T_hat, in the order the diagnosis
    asks for them, composed with the TCP pose the diagnosis passes."""

    n_phases = 1
    use_rgb = False

    def __init__(self, samples, offset=(0.0, 0.0, 0.0)):
        self.t_hats = []
        for s in samples:
            t = s["T_next"].copy()
            t[:3, 3] += offset
            self.t_hats.append(t @ np.linalg.inv(s["T_action"]))

    def predict_clouds(self, clouds, k, tcp_pose=None, next_tcp=False):
        assert next_tcp
        return self.t_hats.pop(0) @ tcp_pose


def _expert_samples(seeds):
    out = []
    for s in seeds:
        out += list(pytax.keyframe_samples(pytax.run_expert("reach_target", s, image_size=IMG)))
    return out


def test_nearest_object_uses_centroids():
    pts = np.array([[0, 0, 0], [0.2, 0, 0], [1, 0, 0], [1.2, 0, 0]], np.float32)
    labels = np.array([3, 3, 5, 5])
    assert nearest_object(np.array([0.9, 0, 0]), pts, labels, {3, 5}) == 5
    assert nearest_object(np.array([0.0, 0, 0]), pts, labels, {3, 5, 9}) == 3
    assert nearest_object(np.zeros(3), pts, labels, {9}) == -1


def test_right_object_rate_of_a_perfect_and_a_shifted_predictor():
    seeds = eval_seeds(3, 0)
    samples = _expert_samples(seeds)
    d = diagnose(Replay(samples), "reach_target", seeds, IMG, progress=False)
    assert d["scenes"] == 3 and d["right_object"] == {"right": 3, "scored": 3, "rate": 1.0}
    (phase,) = d["phases"].values()
    assert phase["samples"] == 3 and phase["trans_mm"] < 1e-6
    assert phase["rot_deg_folded"] <= phase["rot_deg"] < 1e-3
    # 1 m off along x lands nearer another object (or none of them) in no scene that keeps the target
    shifted = diagnose(Replay(samples, np.array([0.0, 0.0, 1.0])), "reach_target", seeds, IMG, progress=False)
    assert abs(next(iter(shifted["phases"].values()))["trans_mm"] - 1000.0) < 1e-3
