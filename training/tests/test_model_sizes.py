"""The model widths ``taxpolicy train`` and ``taxpolicy bench`` take over the preset's."""

import pytest

import taxpolicy.bench
from taxpolicy.cli import main
from taxpolicy.config import get_config, with_model_sizes


def test_given_sizes_replace_the_presets_and_the_rest_stay():
    preset = get_config("cpu")
    cfg = with_model_sizes(get_config("cpu"), emb_dims=96, heads=2)
    assert (cfg.model.emb_dims, cfg.model.n_heads, cfg.model.ff_dims) == (96, 2, preset.model.ff_dims)
    rest = {k: v for k, v in cfg.to_dict()["model"].items() if k not in ("emb_dims", "n_heads")}
    assert rest == {k: v for k, v in preset.to_dict()["model"].items() if k not in ("emb_dims", "n_heads")}
    assert with_model_sizes(get_config("cpu")).to_dict() == preset.to_dict()


@pytest.mark.parametrize(
    ("sizes", "message"),
    [({"emb_dims": 100, "heads": 3}, "divisible"), ({"ff_dims": 0}, "positive"), ({"heads": -2}, "positive")],
)
def test_a_bad_size_is_refused(sizes, message):
    with pytest.raises(ValueError, match=message):
        with_model_sizes(get_config("cpu"), **sizes)


def test_bench_trains_with_the_sizes_given(tmp_path, monkeypatch, capsys):
    seen = {}

    def fake_run_bench(out, tasks, variants, demos, episodes, config, *args):
        seen["config"] = config
        return {"tasks": {}, "work_done": {"demos": 0, "train": 0, "eval": 0}}

    monkeypatch.setattr(taxpolicy.bench, "run_bench", fake_run_bench)
    monkeypatch.setattr(taxpolicy.bench, "markdown_tables", lambda res: "")
    argv = ["bench", "--tasks", "reach_target", "--out", str(tmp_path), "--emb-dims", "96", "--heads", "2"]
    assert main([*argv, "--ff-dims", "192"]) == 0
    model = seen["config"].model
    assert (model.emb_dims, model.n_heads, model.ff_dims) == (96, 2, 192)


def test_train_refuses_heads_that_do_not_divide_the_width(tmp_path, capsys):
    argv = ["train", "--task", "reach_target", "--demos", str(tmp_path), "--out", str(tmp_path / "run")]
    assert main([*argv, "--emb-dims", "100", "--heads", "3"]) == 2
    assert "divisible by model.n_heads" in capsys.readouterr().err
    assert not (tmp_path / "run").exists()


def test_the_bench_tables_name_the_widths(tmp_path):
    cfg = with_model_sizes(get_config("cpu"), emb_dims=96, heads=2, ff_dims=192)
    res = taxpolicy.bench.run_bench(
        tmp_path, ["reach_target"], ["wrist"], config=cfg, report_only=True, log=str
    )
    assert res["widths"] == {"emb_dims": 96, "n_heads": 2, "ff_dims": 192}
    assert "(cpu config, emb 96, 2 heads, FFN 192, 1500 training steps" in taxpolicy.bench.markdown_tables(
        res
    )
