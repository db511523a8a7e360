"""What one test episode did: the record every test loop fills, `vgpl_edu.evaluation.evaluate` and the
agents' own (chapter 5.4.2's `agents.grg_search`); `vgpl_edu.evaluation` computes the metrics over them."""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass
class EpisodeRecord:
    """What one test episode did."""

    episode: int
    """Index of the episode in the evaluation, from 0."""
    seed: int
    """Seed the env was reset with."""
    target: str
    """Category of the target object."""
    success: bool
    """Whether the episode ended at the target (S_i)."""
    steps: int
    """Number of actions taken (p_i)."""
    min_steps: int
    """Shortest path length from the start pose to a goal pose (l_i)."""
    total_reward: float
    """Undiscounted sum of the env's rewards."""
    discounted_reward: float
    """Extrinsic value of Eq. 3.7: gamma**steps if success else 0."""
    path: list[int] = field(default_factory=list)
    """Pose ids visited, start included."""
    house: int = 0
    """Index of the episode's house in the env's list of houses (vector envs over several houses)."""
