"""Tiny configurations shared by the training tests."""

from taxpolicy.config import Config, DataConfig, ModelConfig, TrainConfig


def tiny_config(n_points=64, steps=10, n_phases=2, **train_kw):
    train = dict(
        steps=steps,
        batch_size=4,
        lr=2e-3,
        warmup_steps=20,
        augmentation="none",
        val_every=0,
        log_every=5,
        checkpoint_every=0,
    )
    train.update(train_kw)
    model = ModelConfig(
        n_points=n_points,
        k=8,
        dgcnn_widths=(16, 16, 32, 64),
        emb_dims=64,
        ff_dims=128,
        residual_widths=(64, 32),
        weight_widths=(64, 32),
        rgb_widths=(32,),
        n_phases=n_phases,
    )
    return Config(
        name="tiny", model=model, data=DataConfig(n_points=n_points), train=TrainConfig(**train)
    ).validate()
