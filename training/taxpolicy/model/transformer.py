"""DCP-style cross-attention transformer (TAX-Pose's ``CustomTransformer``).

Encoder-decoder with pre-norm residual blocks: the encoder runs self-attention + FFN over the *other*
cloud (the memory), the decoder runs self-attention over the query cloud, cross-attention into the
memory, then FFN; both end in a LayerNorm. The decoder's last cross-attention probabilities are returned
(B, heads, N_query, N_memory) for the soft correspondences. Dropout is zero, as in the authors' config.

Two kernel options, same parameters: ``layer_norm="native"`` uses torch's fused ``F.layer_norm`` (biased
variance, eps inside the square root) instead of DCP's (x - mean) / (std + eps); ``fused_attention``
runs the attentions whose probabilities are not needed (all but the decoder's cross-attention) through
``F.scaled_dot_product_attention``, which computes the same softmax(q k^T / sqrt(d_k)) v.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from taxpolicy.config import LAYER_NORMS


class LayerNorm(nn.Module):
    """DCP's LayerNorm a * (x - mean) / (std + eps) + b (unbiased std), or with ``kind="native"`` torch's
    a * (x - mean) / sqrt(var + eps) + b (biased variance) in one fused kernel."""

    def __init__(self, dims: int, eps: float = 1e-6, kind: str = "dcp") -> None:
        super().__init__()
        if kind not in LAYER_NORMS:
            raise ValueError(f"layer norm must be one of {LAYER_NORMS}, got {kind!r}")
        self.a = nn.Parameter(torch.ones(dims))
        self.b = nn.Parameter(torch.zeros(dims))
        self.eps, self.kind = eps, kind

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        if self.kind == "native":
            return F.layer_norm(x, self.a.shape, self.a, self.b, self.eps)
        mean = x.mean(-1, keepdim=True)
        std = x.std(-1, keepdim=True)
        return self.a * (x - mean) / (std + self.eps) + self.b


class MultiHeadAttention(nn.Module):
    """forward -> (output, probabilities); the probabilities are None when ``fused`` (then they are
    never materialised)."""

    def __init__(self, dims: int, heads: int, fused: bool = False) -> None:
        super().__init__()
        self.heads, self.d_k, self.fused = heads, dims // heads, fused
        self.q, self.k, self.v, self.o = (nn.Linear(dims, dims) for _ in range(4))

    def forward(self, query: torch.Tensor, memory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        b, nq, d = query.shape
        nm = memory.shape[1]
        q = self.q(query).view(b, nq, self.heads, self.d_k).transpose(1, 2)
        k = self.k(memory).view(b, nm, self.heads, self.d_k).transpose(1, 2)
        v = self.v(memory).view(b, nm, self.heads, self.d_k).transpose(1, 2)
        if self.fused:
            probs = None
            out = F.scaled_dot_product_attention(q, k, v)
        else:
            # Scaling q rather than the (Nq, Nm) scores: the same product, Nm / d_k times fewer multiplies.
            probs = torch.softmax((q * (1.0 / math.sqrt(self.d_k))) @ k.transpose(-2, -1), dim=-1)
            out = probs @ v
        return self.o(out.transpose(1, 2).reshape(b, nq, d)), probs


class FeedForward(nn.Module):
    def __init__(self, dims: int, ff_dims: int) -> None:
        super().__init__()
        self.net = nn.Sequential(nn.Linear(dims, ff_dims), nn.ReLU(), nn.Linear(ff_dims, dims))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class EncoderLayer(nn.Module):
    def __init__(self, dims: int, heads: int, ff_dims: int, norm: str = "dcp", fused: bool = False) -> None:
        super().__init__()
        self.attn, self.ff = MultiHeadAttention(dims, heads, fused), FeedForward(dims, ff_dims)
        self.n1, self.n2 = LayerNorm(dims, kind=norm), LayerNorm(dims, kind=norm)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        h = self.n1(x)
        x = x + self.attn(h, h)[0]
        return x + self.ff(self.n2(x))


class DecoderLayer(nn.Module):
    def __init__(self, dims: int, heads: int, ff_dims: int, norm: str = "dcp", fused: bool = False) -> None:
        super().__init__()
        self.self_attn = MultiHeadAttention(dims, heads, fused)
        self.cross_attn = MultiHeadAttention(dims, heads)  # its probabilities give the correspondences
        self.ff = FeedForward(dims, ff_dims)
        self.n1, self.n2, self.n3 = (LayerNorm(dims, kind=norm) for _ in range(3))

    def forward(self, x: torch.Tensor, memory: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = self.n1(x)
        x = x + self.self_attn(h, h)[0]
        out, probs = self.cross_attn(self.n2(x), memory)
        x = x + out
        return x + self.ff(self.n3(x)), probs


class CrossTransformer(nn.Module):
    """g(query, other) -> (updated query features (B, Nq, D), attention (B, heads, Nq, No))."""

    def __init__(
        self,
        dims: int = 512,
        heads: int = 4,
        ff_dims: int = 1024,
        blocks: int = 1,
        norm: str = "dcp",
        fused_attention: bool = False,
    ) -> None:
        super().__init__()
        self.encoder = nn.ModuleList(
            EncoderLayer(dims, heads, ff_dims, norm, fused_attention) for _ in range(blocks)
        )
        self.decoder = nn.ModuleList(
            DecoderLayer(dims, heads, ff_dims, norm, fused_attention) for _ in range(blocks)
        )
        self.enc_norm, self.dec_norm = LayerNorm(dims, kind=norm), LayerNorm(dims, kind=norm)

    def forward(self, query: torch.Tensor, other: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        memory = other
        for layer in self.encoder:
            memory = layer(memory)
        memory = self.enc_norm(memory)
        x, probs = query, None
        for layer in self.decoder:
            x, probs = layer(x, memory)
        assert probs is not None
        return self.dec_norm(x), probs
