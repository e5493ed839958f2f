"""taxpolicy: the TAX-Policy training, rollout and benchmark package (PyTorch).

The geometry, planner and simulator are Rust, reached through ``pytax``.
"""

__version__ = "0.1.0"
