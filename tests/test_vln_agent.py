"""Section 6.1's models (`vgpl_edu.agents.vln`): the attention of Eq. 6.3-6.6 by hand and in shape,
the two models' steps, the losses, and learning on a toy batch whose instruction names the way."""
import numpy as np
import pytest
import torch
from torch import nn

from vgpl_edu.agents import vln
from vgpl_edu.utils import TorchThreads

D, L, K, V = 6, 5, 4, 20  # feature size, words, candidates, vocabulary


def test_attend_by_hand():
    W = nn.Linear(2, 2, bias=False)
    with torch.no_grad():
        W.weight.copy_(torch.eye(2))
    query = torch.tensor([[1.0, 0.0]])
    keys = torch.tensor([[[2.0, 0.0], [0.0, 5.0], [1.0, 1.0]]])
    with torch.no_grad():
        weights, context = vln.attend(query, keys, W)
        masked, _ = vln.attend(query, keys, W, torch.tensor([[True, True, False]]))
    scores = np.array([2.0, 0.0, 1.0])  # key_i . query
    expected = np.exp(scores) / np.exp(scores).sum()
    np.testing.assert_allclose(weights.numpy()[0], expected, rtol=1e-6)
    np.testing.assert_allclose(context.numpy()[0], expected @ keys.numpy()[0], rtol=1e-6)
    np.testing.assert_allclose(masked.numpy()[0], [np.exp(2) / (np.exp(2) + 1), 1 / (np.exp(2) + 1), 0.0], rtol=1e-6)


def _obs(B: int, rng) -> dict[str, torch.Tensor]:
    mask = np.ones((B, K), dtype=bool)
    mask[:, -1] = False  # one padded candidate
    tokens = rng.integers(2, V, size=(B, L))
    tokens[:, -2:] = 0
    return {"instruction": torch.from_numpy(tokens), "views": torch.randn(B, 36, D),
            "candidates": torch.randn(B, K, D), "candidate_mask": torch.from_numpy(mask)}


@pytest.mark.parametrize("model", vln.MODELS)
def test_the_attention_shapes_and_the_padded_candidate(model):
    torch.manual_seed(0)
    agent = vln.VLNAgent(V, D, vln.VLNConfig(model=model, hidden=8, embedding=4, dropout=0.0))
    obs = _obs(3, np.random.default_rng(0))
    u, u_mask = agent.encode_instruction(obs["instruction"])
    assert u.shape == (3, L, 8) and u_mask.tolist() == [[True, True, True, False, False]] * 3  # Eq. 6.2
    logits, h, state, attention = agent.step(u, u_mask, obs, agent.initial_state(3))
    assert logits.shape == (3, K) and h.shape == (3, 8)
    assert torch.isinf(logits[:, -1]).all() and torch.isfinite(logits[:, :-1]).all()
    assert attention["views"].shape == (3, 36) and attention["words"].shape == (3, L)
    for a in attention.values():
        torch.testing.assert_close(a.sum(1), torch.ones(3))
    assert (attention["words"][:, -2:] == 0).all()  # padding words get no attention
    if model == "hierarchical":  # Eq. 6.5: the sub-goal is queried by the mean view, not by any state
        beta, u_tilde = agent.subgoal(u, u_mask, obs["views"], agent.initial_state(3)["h"])
        torch.testing.assert_close(beta, attention["words"])
        torch.testing.assert_close(u_tilde, torch.einsum("bl,blh->bh", beta, u))
    else:  # Eq. 6.3: the views are attended by h~_{t-1}: zeros at the start, so uniformly
        torch.testing.assert_close(attention["views"], torch.full((3, 36), 1 / 36))


def test_config_checks():
    with pytest.raises(ValueError, match="model"):
        vln.VLNConfig(model="speaker")
    with pytest.raises(ValueError, match="extra_low_level"):
        vln.VLNConfig(model="follower", extra_low_level=True)
    with pytest.raises(ValueError, match="teacher_iterations"):
        vln.VLNConfig(teacher_iterations=-1)


class ToyBatch:
    """A corridor of viewpoints 0..n-1 and a start at 0 of each episode: the instruction's one word
    says which viewpoint to stop at (word 2 + goal). Candidate 1 moves on, 0 stops. The candidates'
    features carry nothing of the goal, so only the words can tell where to stop. View j of the
    panorama is distinct (it shows "landmark j"), so attending to the view the word names carries
    the goal into the hierarchical low level, the only way Eq. 6.6 lets the sub-goal in."""

    def __init__(self, goals, n: int = 5):
        self.goals, self.n = np.asarray(goals), n

    def _obs(self):
        B = len(self.goals)
        cands = np.zeros((B, 3, D), np.float32)
        cands[:, 1, 0] = 1.0  # "move on"
        cands[:, 1, 1] = self.pos / self.n  # where the agent stands (what it sees)
        mask = np.zeros((B, 3), bool)
        mask[:, :2] = True
        views = np.zeros((B, 36, D), np.float32)
        views[:, :, 1] = (self.pos / self.n)[:, None]
        views[:, :, 2] = np.arange(36) / 36  # landmark j
        views[:, np.arange(36), 3 + np.arange(36) % 3] = 1.0
        tokens = np.zeros((B, 3), np.int64)
        tokens[:, 0] = 2 + self.goals
        return {"instruction": tokens, "views": views, "candidates": cands, "candidate_mask": mask}

    def reset(self):
        self.pos = np.zeros(len(self.goals))
        self.done = np.zeros(len(self.goals), bool)
        self.stopped_at = np.full(len(self.goals), -1)
        self.t = 0
        return self._obs()

    def step(self, actions):
        self.t += 1
        for b, a in enumerate(actions):
            if self.done[b]:
                continue
            if a == 0 or self.t >= 2 * self.n:
                self.done[b], self.stopped_at[b] = True, self.pos[b]
            else:
                self.pos[b] = min(self.pos[b] + 1, self.n - 1)
        return self._obs(), self.done.copy()

    def teacher_actions(self):
        return np.where(self.pos >= self.goals, 0, 1).astype(np.int64)

    def distance_to_goal(self):
        return np.abs(self.goals - self.pos).astype(float)

    def metrics(self):
        return [{"success": float(s == g), "spl": float(s == g), "nav_error": float(abs(s - g)),
                 "oracle_success": float(s >= g)} for s, g in zip(self.stopped_at, self.goals)]


@pytest.mark.parametrize("model", vln.MODELS)
def test_both_models_learn_to_stop_where_the_word_says(model):
    goals = np.arange(1, 5)
    cfg = vln.VLNConfig(model=model, hidden=16, embedding=8, dropout=0.0, teacher_iterations=100,
                        student_iterations=60, batch=8, lr=1e-2, seed=2)
    make = lambda rng: ToyBatch(rng.choice(goals, size=8))  # noqa: E731
    agent, record = vln.train(cfg, make, vocab_size=8, feature_dim=D, quiet=True)
    assert record["phase"].count("teacher") == 100 and record["phase"][-1] == "student"
    assert np.mean(record["loss"][-20:]) < np.mean(record["loss"][:20])
    result = vln.summarize(vln.evaluate_routes(agent, ToyBatch(np.repeat(goals, 3))))
    assert result["SR"] >= 0.9  # a random stop would be right a quarter of the time
    assert 0 <= result["SPL"] <= result["SR"] <= result["OSR"] <= 1


@TorchThreads(1)  # one thread: deterministic and, on a busy machine, fast
def _a2c_training(il_weight: float, monkeypatch=None, imitation_scale: float = 1.0):
    """The weights after three batches of A2C fine-tuning alone (no imitation before it) and the record;
    with `monkeypatch`, the rollouts' imitation loss is multiplied by `imitation_scale`."""
    if monkeypatch is not None:
        rollout = vln.rollout

        def scaled(*args, **kwargs):
            out = rollout(*args, **kwargs)
            return {**out, "loss": imitation_scale * out["loss"]}
        monkeypatch.setattr(vln, "rollout", scaled)
    cfg = vln.VLNConfig(hidden=16, embedding=8, dropout=0.0, teacher_iterations=0, student_iterations=0,
                        a2c_iterations=3, il_weight=il_weight, batch=4, seed=3)
    agent, record = vln.train(cfg, lambda rng: ToyBatch(rng.integers(1, 5, size=4)), 8, D, True)
    return torch.cat([p.detach().flatten() for p in agent.parameters()]), record


def test_a2c_fine_tuning_mixes_in_the_imitation_loss_by_il_weight(monkeypatch):
    mixed, record = _a2c_training(1.0)
    assert record["phase"] == ["a2c"] * 3
    assert not torch.equal(mixed, _a2c_training(0.0)[0])  # il_weight is used
    with monkeypatch.context() as m:  # il_weight 0: the imitation loss gives no gradient, whatever its size
        assert torch.equal(_a2c_training(0.0, m, imitation_scale=1e3)[0], _a2c_training(0.0)[0])
    with monkeypatch.context() as m:  # il_weight 1: it does
        assert not torch.equal(_a2c_training(1.0, m, imitation_scale=1e3)[0], mixed)
    agent = vln.VLNAgent(8, D, vln.VLNConfig(hidden=16, embedding=8, dropout=0.0))
    batch = ToyBatch([2, 3])
    loss = vln.a2c_loss(vln.rollout(agent, batch, "student"), batch.metrics(), 0.9)
    assert torch.isfinite(loss) and loss.requires_grad


class NoTeacherBatch(ToyBatch):
    def teacher_actions(self):
        raise AssertionError("a greedy test asked the expert")


def test_a_greedy_test_never_asks_the_teacher():
    agent = vln.VLNAgent(8, D, vln.VLNConfig(hidden=8, embedding=4))
    out = vln.rollout(agent, NoTeacherBatch([1, 3]), "greedy", record=True)
    assert out["loss"] is None and len(out["trace"]) == out["alive"].shape[1]
    assert len(vln.evaluate_routes(agent, NoTeacherBatch([1, 2, 4]))) == 3
    with pytest.raises(AssertionError, match="expert"):  # training does ask it
        vln.rollout(agent, NoTeacherBatch([1]), "student")


def test_the_experiments_test_path_never_asks_the_teacher(monkeypatch):
    """Table 6.1's test of a learned method (`experiments.vln.test_method`, on both smoke splits), with an untrained
    agent in place of the trained one and the world's expert refusing to answer."""
    from vgpl_edu.envs import vln as world, vln_data
    from vgpl_edu.envs.vln_batch import VLNBatch
    from vgpl_edu.experiments import vln as V
    from vgpl_edu.experiments.vln import tables as VT

    def refuse(self):
        raise AssertionError("a greedy test asked the expert")
    vocab = vln_data.load_vocab("smoke")
    agent = vln.VLNAgent(len(vocab), world.FEATURE_DIM + world.ANGLE_DIM, vln.VLNConfig(hidden=8, embedding=4))
    monkeypatch.setattr(VT, "trained_agent", lambda method, budget, seed: agent)
    monkeypatch.setattr(VLNBatch, "teacher_actions", refuse)
    out = V.test_method("follower", "smoke", 1)
    assert set(out) == set(V.SPLITS) and all(r["episodes"] > 0 and 0 <= r["SR"] <= 1 for r in out.values())


def test_rollout_records_the_attention_per_step():
    agent = vln.VLNAgent(8, D, vln.VLNConfig(model="hierarchical", hidden=8, embedding=4))
    out = vln.rollout(agent, ToyBatch([1, 3]), "teacher", record=True)
    assert len(out["trace"]) == out["alive"].shape[1] == 4  # the teacher stops at 3 after 3 moves
    assert out["trace"][0]["words"].shape == (2, 3) and out["alive"].sum() == 2 + 4
    with pytest.raises(ValueError, match="mode"):
        vln.rollout(agent, ToyBatch([1]), "beam")


def test_a_watcher_changes_no_trained_number():
    """`train`'s on_update (notebook 05's live curve tests the follower there) changes nothing it computes."""
    from vgpl_edu.envs import vln as world, vln_data
    from vgpl_edu.experiments import vln as V

    data, vocab = vln_data.load_dataset("smoke"), vln_data.load_vocab("smoke")
    cfg = vln.VLNConfig(teacher_iterations=3, student_iterations=3, batch=4, seed=2)
    make, D = V._sampler(data["train"], vocab, cfg.batch), world.FEATURE_DIM + world.ANGLE_DIM
    plain, record = vln.train(cfg, make, len(vocab), D, quiet=True)
    test, seen = V.episode_batch(V.episodes(data["val_seen"]), vocab), []

    def look(updates, agent):
        seen.append(updates)
        vln.evaluate_routes(agent, test)

    watched, again = vln.train(cfg, make, len(vocab), D, quiet=True, on_update=look)
    assert seen == list(range(7)) and again["loss"] == record["loss"]
    assert all(torch.equal(a, b) for a, b in zip(plain.state_dict().values(), watched.state_dict().values()))
