"""The networks that more than one method uses, written once (a method module imports them from here,
never from another method module).

In reading order:

- chapter 2, Figure 2.4: `SearchPolicyNet`, the object-search policy (unshared view / target FC
  layers, fusion with the detector's location map, one `SceneHead` per scene): chapter 2's A2C
  (`agents.a2c`) and chapter 4's method b) (`agents.gaple`);
- chapter 3, Figure 3.2: `SearchTrunk`, the high level's trunk (the segmentation's channels
  reduced by a 1 x 1 convolution; segmentation, depth and target each through a fully connected
  layer; concatenated and fused), which DQN, A2C, Option-Critic and SCENE PRIORS share with HIEM's
  high level; `HighLevelNet`, Q_h^e(s, g, sg) and term(s, g, sg) on that trunk; `LowLevelNet`, the
  low level Q_l^e(s, g, sg, a) or the proxy Q_l^i(s, sg, a) (HIEM; chapter 5.4.2's high levels in
  the houses, `agents.grg_search`);
- chapter 5: `QNetwork`, the goal grid's conv net of every DQN (`agents.dqn`) and of HRL-GRG's
  high level (`agents.hrl_grg`), whose low level is a trained `dqn` network.
"""
from __future__ import annotations

import torch
from torch import nn

from ..vision.search_scene import GRID
from ..world.catalog import CATEGORY_NAMES
from .search import HIDDEN, HISTORY, SIZE


# ---------------------------------------------------------------- chapter 2: the object-search policy (Figure 2.4)
class SceneHead(nn.Module):
    """The scene-specific layer: FC + ReLU, then the policy logits and the value."""

    def __init__(self, in_dim: int, hidden: int, num_actions: int) -> None:
        super().__init__()
        self.fc = nn.Linear(in_dim, hidden)
        self.policy = nn.Linear(hidden, num_actions)
        self.value = nn.Linear(hidden, 1)

    def forward(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        h = torch.relu(self.fc(x))
        return self.policy(h), self.value(h).squeeze(1)


class SearchPolicyNet(nn.Module):
    """Figure 2.4: unshared view / target FC layers, fusion with the location map, one head per scene.

    The target-image features are a frozen table (one row per catalog category, `target_table`),
    looked up by the env's one-hot "target"; it is rebuilt from the scenes, not saved with the
    weights (a non-persistent buffer: `make_net(..., target_features=target_table(scenes))`).
    """

    def __init__(self, feature_dim: int, num_scenes: int = 1, num_actions: int = 8, proj_dim: int = 256,
                 fusion_dim: int = 256, head_dim: int = 128, location_dim: int = GRID * GRID) -> None:
        super().__init__()
        self.register_buffer("target_features", torch.zeros(len(CATEGORY_NAMES), feature_dim), persistent=False)
        self.view_fc = nn.Linear(feature_dim, proj_dim)
        self.target_fc = nn.Linear(feature_dim, proj_dim)  # not shared with view_fc
        self.fusion = nn.Linear(2 * proj_dim + location_dim, fusion_dim)
        self.heads = nn.ModuleList([SceneHead(fusion_dim, head_dim, num_actions) for _ in range(num_scenes)])
        self.num_actions = num_actions

    def forward(self, features: torch.Tensor, location: torch.Tensor, scene: torch.Tensor,
                target: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """features: (B, D) view features; location: (B, 25); scene: (B,) ints; target: (B, C)
        one-hot. Returns policy logits (B, A) and values (B,)."""
        target_features = target @ self.target_features  # (B, D)
        fused = torch.relu(self.fusion(torch.cat(
            [torch.relu(self.view_fc(features)), torch.relu(self.target_fc(target_features)), location], dim=1)))
        logits = fused.new_zeros(len(fused), self.num_actions)
        value = fused.new_zeros(len(fused))
        for s, head in enumerate(self.heads):  # each sample through its own scene's head
            rows = scene == s
            if rows.any():
                logits[rows], value[rows] = head(fused[rows])
        return logits, value


# ---------------------------------------------------------------- chapter 3: the house-search networks (Figure 3.2)
def _fc(n_in: int, n_out: int) -> nn.Sequential:
    return nn.Sequential(nn.Flatten(), nn.Linear(n_in, n_out), nn.ReLU())


class SearchTrunk(nn.Module):
    """The high-level network's trunk of Figure 3.2 -> the embedding fusion (B, hidden).

    Inputs: `semantic` (B, H, K, 10, 10), H frames of K per-category masks, each frame's K channels
    reduced to one by a 1 x 1 convolution; `depth` (B, H, 10, 10); `target` (B, T) one-hot. Each
    goes through its own fully connected layer; the three are concatenated and fused by another.
    """

    def __init__(self, n_classes: int, n_targets: int, history: int = HISTORY, size: int = SIZE,
                 hidden: int = HIDDEN) -> None:
        super().__init__()
        self.hidden = hidden
        self.reduce = nn.Conv2d(n_classes, 1, kernel_size=1)  # the segmentation's channels -> 1
        self.semantic_fc = _fc(history * size * size, hidden)
        self.depth_fc = _fc(history * size * size, hidden)
        self.target_fc = _fc(n_targets, hidden)
        self.fusion = nn.Sequential(nn.Linear(3 * hidden, hidden), nn.ReLU())

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor) -> torch.Tensor:
        # the 1 x 1 convolution K -> 1 channel, as one contraction (the same numbers, several times faster here)
        reduced = torch.einsum("bhkyx,k->bhyx", semantic, self.reduce.weight[0, :, 0, 0]) + self.reduce.bias[0]
        return self.fusion(torch.cat([self.semantic_fc(reduced), self.depth_fc(depth), self.target_fc(target)], dim=1))


class HighLevelNet(nn.Module):
    """Q_h^e(s, g, sg) and term(s, g, sg) over every sub-goal, on one trunk (Figure 3.2): the
    `SearchTrunk` (the segmentation's channels reduced by a 1 x 1 convolution; segmentation, depth
    and target through their own layers, fused), then one layer to Q_h^e per sub-goal and a
    second one (sigmoid) to term. Inputs: `semantic` (B, H, C, 10, 10), `depth` (B, H, 10, 10),
    `target` (B, T) one-hot."""

    def __init__(self, n_classes: int, n_targets: int, n_subgoals: int, history: int = HISTORY, size: int = SIZE,
                 hidden: int = HIDDEN) -> None:
        super().__init__()
        self.trunk = SearchTrunk(n_classes, n_targets, history, size, hidden)
        self.q_head = nn.Linear(hidden, n_subgoals)
        self.term_head = nn.Linear(hidden, n_subgoals)

    @property
    def reduce(self) -> nn.Conv2d:
        return self.trunk.reduce

    def forward(self, semantic: torch.Tensor, depth: torch.Tensor, target: torch.Tensor
                ) -> tuple[torch.Tensor, torch.Tensor]:
        z = self.trunk(semantic, depth, target)
        return self.q_head(z), torch.sigmoid(self.term_head(z))


class LowLevelNet(nn.Module):
    """Q_l^e(s, g, sg, a) (with the target input) or the proxy Q_l^i(s, sg, a) (without).

    Inputs: `subgoal_mask` (B, H, 10, 10), the sub-goal's channel of the segmentation history;
    `depth` (B, H, 10, 10); `target` (B, T) one-hot, only for the extrinsic low level. Each input
    through its own fully connected layer, concatenated, fused, then one layer to the action values.
    """

    def __init__(self, n_actions: int, n_targets: int | None = None, history: int = HISTORY, size: int = SIZE,
                 hidden: int = HIDDEN) -> None:
        super().__init__()
        self.mask_fc = _fc(history * size * size, hidden)
        self.depth_fc = _fc(history * size * size, hidden)
        self.target_fc = None if n_targets is None else _fc(n_targets, hidden)
        n_in = (2 if n_targets is None else 3) * hidden
        self.fusion = nn.Sequential(nn.Linear(n_in, hidden), nn.ReLU())
        self.q_head = nn.Linear(hidden, n_actions)

    def start_from(self, proxy: "LowLevelNet") -> "LowLevelNet":
        """Make this extrinsic low level compute exactly the proxy's values (the target's weights in
        the fusion layer zero): Q_l^e starts as Q_l^i and learns from there. Returns self."""
        if self.target_fc is None or proxy.target_fc is not None:
            raise ValueError("start_from copies a proxy (no target input) into an extrinsic low level (with one)")
        with torch.no_grad():
            for mine, theirs in ((self.mask_fc, proxy.mask_fc), (self.depth_fc, proxy.depth_fc), (self.q_head, proxy.q_head)):
                mine.load_state_dict(theirs.state_dict())
            n = proxy.fusion[0].in_features
            self.fusion[0].weight[:, :n] = proxy.fusion[0].weight
            self.fusion[0].weight[:, n:] = 0.0
            self.fusion[0].bias.copy_(proxy.fusion[0].bias)
        return self

    def forward(self, subgoal_mask: torch.Tensor, depth: torch.Tensor, target: torch.Tensor | None = None
                ) -> torch.Tensor:
        parts = [self.mask_fc(subgoal_mask), self.depth_fc(depth)]
        if self.target_fc is not None:
            if target is None:
                raise ValueError("the extrinsic low level Q_l^e(s, g, sg, a) needs the target one-hot")
            parts.append(self.target_fc(target))
        return self.q_head(self.fusion(torch.cat(parts, dim=1)))


# ---------------------------------------------------------------- chapter 5: the goal grid's Q network
class QNetwork(nn.Module):
    """conv(50, 3x3) - maxpool - conv(100, 3x3) - maxpool - FC100 - out, on (C, 7, 7) windows.

    Pooling rounds up ("SAME" padding, as in TensorFlow): 7 -> 4 -> 2. Rounding down would
    drop the window's last row and column, and the agent would be blind on two sides.
    The convolutions run in torch's channels-last layout: the same numbers, about twice as fast
    on a CPU for these small images.
    """

    def __init__(self, in_channels: int, out_dim: int, extra_dim: int = 0, hidden: int = 100) -> None:
        super().__init__()
        self.conv = nn.Sequential(  # pool before ReLU: the same numbers (ReLU is monotone), less to rectify
            nn.Conv2d(in_channels, 50, 3, padding=1), nn.MaxPool2d(2, ceil_mode=True), nn.ReLU(),  # (50, 4, 4)
            nn.Conv2d(50, 100, 3, padding=1), nn.MaxPool2d(2, ceil_mode=True), nn.ReLU(),  # (100, 2, 2)
            nn.Flatten(),
        )
        self.head = nn.Sequential(nn.Linear(400 + extra_dim, hidden), nn.ReLU(), nn.Linear(hidden, out_dim))
        self.to(memory_format=torch.channels_last)

    def forward(self, x: torch.Tensor, extra: torch.Tensor | None = None) -> torch.Tensor:
        h = self.conv(x.contiguous(memory_format=torch.channels_last))
        if extra is not None:
            h = torch.cat([h, extra], dim=1)
        return self.head(h)
