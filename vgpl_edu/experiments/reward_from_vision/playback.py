"""Chapter 2's episodes for the notebook: which test episode to show of a method, and one test episode
as `vgpl_edu.playback` records with the rewards a reward function would have paid along it."""
from __future__ import annotations

from ...agents.a2c import A2CConfig
from ...envs.object_search import ObjectSearchEnv
from ...envs.records import EpisodeRecord
from ...evaluation import EvaluationResult
from ...playback import StepRecord, house_records
from ...rewards import reward_sequence
from ...vision.search_scene import SearchScene


def shown_episode(result: EvaluationResult) -> int:
    """The test episode a notebook shows of a method: the first of the fixed list that `result`
    solves (0 if it solves none). Episode i starts from the same pose for every method and seed
    (`evaluate_method`), so the other methods' episode i is their run from the same start."""
    return next((r.episode for r in result.records if r.success), 0)


def episode_records(scenes: list[SearchScene], record: EpisodeRecord, max_steps: int | None = None,
                    reward: str | None = "ours", k: float = A2CConfig.k) -> list[StepRecord]:
    """One test episode of `evaluate_method` on `scenes` as `vgpl_edu.playback` records (one per
    step, the start included), for `plotting.animate_episode`.

    The map shows the episode's scene with the target outlined and its goal poses; the views are
    the camera's; Phi is the target's true share of the view; the goal test is the env's. The test
    env pays no reward, so `reward` ("ours", "RF2" or "RF1") gives the rewards that reward function
    would pay along this path, as training paid them: "ours" and "RF2" on the detector's box areas
    of the scene, k per unit of image share (the A2C default, `A2CConfig.k`), the record of "ours"
    starting with the view at the start; None gives no reward (the captions then show none).
    max_steps keeps the first max_steps actions.
    """
    if not 0 <= record.house < len(scenes):
        raise ValueError(f"record.house {record.house} is not a scene index; there are {len(scenes)} scenes")
    scene = scenes[record.house]
    if record.target not in scene.targets:
        raise ValueError(f"record.target {record.target!r} is not a target of scene {scene.name!r}")
    if max_steps is not None and max_steps < 0:
        raise ValueError(f"max_steps must be >= 0 or None; got {max_steps!r}")
    path = [int(p) for p in record.path]
    env = ObjectSearchEnv(scene.house, target=record.target, action_set="search8", backend="tabulated",
                          observation=("depth10",))
    goals, is_goal, _ = env.ctx.goals(record.target)
    rewards = None
    if reward is not None:
        areas = scene.areas[scene.targets.index(record.target)][path]
        rewards = reward_sequence(reward, areas, k / scene.image_pixels, at_goal=is_goal[path])[1:]
    return house_records(scene.house, env.lattice, path, record.target, goals=goals, is_goal=is_goal,
                         camera=env.camera, rewards=rewards, max_steps=max_steps)

