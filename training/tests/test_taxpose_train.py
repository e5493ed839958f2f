import csv
import json

import numpy as np
import torch
from _taxpose_tiny import tiny_config

from taxpolicy import cli
from taxpolicy.config import Config, get_config
from taxpolicy.model import build_model
from taxpolicy.synthetic import synthetic_samples
from taxpolicy.train import spawn_distributed, train


def _rows(path):
    with open(path) as fh:
        return list(csv.DictReader(fh))


def _state(model):
    return {k: v.clone() for k, v in model.state_dict().items()}


def test_training_is_deterministic_per_seed(tmp_path):
    cfg = tiny_config(steps=4, augmentation="se3", log_every=1)
    samples = synthetic_samples(2, seed=1)
    a = train(cfg, samples, None, tmp_path / "a", progress=False)
    b = train(cfg, samples, None, tmp_path / "b", progress=False)
    assert [h["loss"] for h in a.history] == [h["loss"] for h in b.history]
    sa, sb = _state(a.model), _state(b.model)
    assert all(torch.equal(sa[k], sb[k]) for k in sa)
    cfg.train.seed = 1
    c = train(cfg, samples, None, tmp_path / "c", progress=False)
    assert [h["loss"] for h in a.history] != [h["loss"] for h in c.history]


def test_resume_continues_from_checkpoint(tmp_path):
    cfg = tiny_config(steps=4, log_every=1)
    samples = synthetic_samples(1, seed=2)
    train(cfg, samples, samples, tmp_path, progress=False)
    r = train(cfg, samples, samples, tmp_path, steps=6, resume=True, progress=False)
    assert r.step == 6 and [h["step"] for h in r.history] == [5, 6]
    rows = _rows(tmp_path / "metrics.csv")
    assert [int(x["step"]) for x in rows] == [1, 2, 3, 4, 5, 6]
    assert rows[-1]["val_rot_deg_p1"] != ""
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=False)["step"] == 6


def test_ddp_two_processes_gloo(tmp_path):
    cfg = tiny_config(n_points=32, steps=3, log_every=1)
    cfg.model.k = 4
    samples = synthetic_samples(1, seed=3)
    spawn_distributed(cfg, samples, samples, tmp_path, world_size=2, dump_rank_weights=True)
    w0 = torch.load(tmp_path / "rank0_weights.pt")
    w1 = torch.load(tmp_path / "rank1_weights.pt")
    # DDP keeps the parameters of the replicas in sync (BatchNorm running stats stay per rank)
    params = [n for n, _ in build_model(cfg.model).named_parameters()]
    assert params and all(torch.equal(w0[k], w1[k]) for k in params)
    ckpt = torch.load(tmp_path / "checkpoint.pt", weights_only=False)
    assert ckpt["step"] == 3 and len(ckpt["generators"]) == 2
    assert len(_rows(tmp_path / "metrics.csv")) == 3


def test_config_roundtrip_and_presets():
    for name in ("cpu", "paper"):
        cfg = get_config(name)
        assert Config.from_json(cfg.to_json()).to_dict() == cfg.to_dict()
    paper = get_config("paper")
    assert paper.model.dgcnn_widths == (64, 64, 128, 256) and paper.model.emb_dims == 512
    assert paper.train.lr == 1e-4 and paper.train.batch_size == 8 and paper.model.n_points == 512


def test_cli_train_from_demo_dir(tmp_path, monkeypatch):
    import taxpolicy.data

    demos = tmp_path / "demos"
    demos.mkdir()
    for i in range(3):
        (demos / f"ep{i}.mcap").write_bytes(b"demo")
    monkeypatch.setattr(taxpolicy.data, "read_demo_samples", lambda p: synthetic_samples(1, seed=len(str(p))))
    out = tmp_path / "run"
    args = ["train", "--task", "reach_target", "--demos", str(demos), "--out", str(out), "--steps", "2"]
    assert cli.main([*args, "--phase-weights", "3", "1", "--no-progress"]) == 0
    cfg = json.loads((out / "config.json").read_text())
    assert cfg["task"] == "reach_target" and cfg["model"]["n_phases"] == 2 and cfg["train"]["steps"] == 2
    assert cfg["train"]["phase_weights"] == [3.0, 1.0]
    rows = _rows(out / "metrics.csv")
    assert rows[-1]["step"] == "2" and np.isfinite(float(rows[-1]["val_trans_mm"]))
    assert (out / "checkpoint.pt").exists()
    assert cfg["model"]["shape_features"]  # the cpu preset's; used only with --rgb
    args[args.index(str(out))] = str(tmp_path / "run_off")
    assert cli.main([*args, "--rgb", "--no-shape-features", "--no-progress"]) == 0
    off = json.loads((tmp_path / "run_off" / "config.json").read_text())["model"]
    assert off["use_rgb"] and not off["shape_features"]
