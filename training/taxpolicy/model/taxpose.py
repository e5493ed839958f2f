"""TAX-Pose cross-pose network (``ResidualFlow_DiffEmbTransformer``, taxpose-facts.md section 1)."""

from __future__ import annotations

import torch
from torch import nn

from taxpolicy.config import SHAPE_CHANNELS, ModelConfig
from taxpolicy.model.dgcnn import DGCNN, knn_graph
from taxpolicy.model.frames import model_to_world
from taxpolicy.model.heads import ResidualFlowHead, RGBFusion, svd_weights
from taxpolicy.model.svd import two_way_svd
from taxpolicy.model.transformer import CrossTransformer


class TaxPoseModel(nn.Module):
    """Predicts the cross-pose T_hat that moves the action cloud to its goal relative to the anchor.

    ``forward`` takes world-frame (B, N, 3) clouds and a (B, n_phases) one-hot. Internally both clouds
    are expressed in the model frame p_m = s (p - o), o the anchor centroid and s ``coord_scale``; each
    cloud is mean-centred again for its DGCNN. Flows, losses and the SVD live in the model frame.

    With ``use_rgb`` the per-point colour is fused late (``RGBFusion`` after each DGCNN) and, with
    ``rgb_edges`` as well, early: the DGCNN edges are built from [xyz, rgb] (the kNN graph stays on xyz).
    With ``shape_features`` the colour tensors carry 3 + ``SHAPE_CHANNELS`` channels
    (``clouds.shape_features``).

    Inputs are prepared tensors (``cfg.n_points`` points, RGB in [0, 1]); raw observations go through
    ``taxpolicy.predictor.CloudPredictor``. ``action_graph`` / ``anchor_graph`` (B, N, k) are the clouds'
    kNN graphs when the caller already has them (the predictor's come from ``pytax.knn``); without
    them the model builds them with ``knn_graph``. The graph is a set of neighbours per point (the
    encoder's max over them ignores their order), so a graph with the same neighbour sets gives the
    same output.
    """

    def __init__(self, cfg: ModelConfig) -> None:
        super().__init__()
        self.cfg = cfg
        d = cfg.emb_dims

        self.rgb_edges = cfg.use_rgb and cfg.rgb_edges
        channels = 3 + (SHAPE_CHANNELS if cfg.uses_shape_features else 0)

        def encoder() -> DGCNN:
            extra = channels if self.rgb_edges else 0
            return DGCNN(cfg.dgcnn_widths, d, cfg.k, cfg.edge_mode, extra, cfg.dgcnn_layout)

        self.encoder_action, self.encoder_anchor = encoder(), encoder()
        if cfg.use_rgb:
            self.rgb_action = RGBFusion(d, cfg.rgb_widths, channels)
            self.rgb_anchor = RGBFusion(d, cfg.rgb_widths, channels)
        self.proj_onehot = nn.Linear(cfg.n_phases, d)

        def transformer() -> CrossTransformer:
            return CrossTransformer(
                d, cfg.n_heads, cfg.ff_dims, cfg.n_blocks, cfg.layer_norm, cfg.fused_attention
            )

        self.transformer_action, self.transformer_anchor = transformer(), transformer()

        def head() -> ResidualFlowHead:
            return ResidualFlowHead(d, cfg.residual_widths, cfg.weight_widths, cfg.residual_on)

        self.head_action, self.head_anchor = head(), head()

    def forward(
        self,
        action_points: torch.Tensor,
        anchor_points: torch.Tensor,
        phase: torch.Tensor,
        action_rgb: torch.Tensor | None = None,
        anchor_rgb: torch.Tensor | None = None,
        action_graph: torch.Tensor | None = None,
        anchor_graph: torch.Tensor | None = None,
    ) -> dict[str, torch.Tensor]:
        cfg, s = self.cfg, self.cfg.coord_scale
        origin = anchor_points.mean(dim=1, keepdim=True)
        x = s * (action_points - origin)
        y = s * (anchor_points - origin)
        xc = x - x.mean(dim=1, keepdim=True)
        yc = y - y.mean(dim=1, keepdim=True)
        if cfg.use_rgb and (action_rgb is None or anchor_rgb is None):
            raise ValueError("this model was configured with use_rgb: pass action_rgb and anchor_rgb")
        early_a, early_b = (action_rgb, anchor_rgb) if self.rgb_edges else (None, None)
        graph_a = knn_graph(xc, cfg.k) if action_graph is None else action_graph
        graph_b = knn_graph(yc, cfg.k) if anchor_graph is None else anchor_graph
        phi_a = self.encoder_action(xc, graph_a, early_a)
        phi_b = self.encoder_anchor(yc, graph_b, early_b)
        if cfg.use_rgb:
            phi_a = self.rgb_action(phi_a, action_rgb)
            phi_b = self.rgb_anchor(phi_b, anchor_rgb)
        cond = self.proj_onehot(phase.to(phi_a.dtype)).unsqueeze(1)
        phi_a, phi_b = phi_a + cond, phi_b + cond
        ta, attn_a = self.transformer_action(phi_a, phi_b)
        tb, attn_b = self.transformer_anchor(phi_b, phi_a)
        phi_a, phi_b = phi_a + ta, phi_b + tb
        flow_a, logit_a, corr_a = self.head_action(phi_a, attn_a, x, y)
        flow_b, logit_b, corr_b = self.head_anchor(phi_b, attn_b, y, x)
        w_a = svd_weights(logit_a, cfg.softmax_temperature)
        w_b = svd_weights(logit_b, cfg.softmax_temperature)
        t_model = two_way_svd(x, flow_a, w_a, y, flow_b, w_b)
        return {
            "action": x,
            "anchor": y,
            "flow_action": flow_a,
            "flow_anchor": flow_b,
            "corr_flow_action": corr_a,
            "corr_flow_anchor": corr_b,
            "weights_action": w_a,
            "weights_anchor": w_b,
            "T_model": t_model,
            "T_world": model_to_world(t_model, origin, s),
            "origin": origin,
        }
