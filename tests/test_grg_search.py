"""Chapter 5.4.2's settings (`vgpl_edu.experiments.grg_search`): the room and goal splits are disjoint
where they should be, fixed, and never an earlier chapter's houses; the tasks carry 5.4.2's sizes."""
import pytest

from vgpl_edu.experiments import grg_search as G


def test_rooms_and_goals_split_disjointly_and_reproducibly():
    for kind in G.ROOM_KINDS:
        for budget in ("smoke", "paper", "full"):
            seen, unseen = G.room_seeds(kind, "seen", budget), G.room_seeds(kind, "unseen", budget)
            assert len(seen) == G.RoomScale.at(budget).train_rooms and not set(seen) & set(unseen)
        # a bigger budget keeps the smaller one's rooms: its training rooms never become test rooms
        assert set(G.room_seeds(kind, "seen", "paper")) <= set(G.room_seeds(kind, "seen", "full"))
        assert not set(G.room_seeds(kind, "seen", "full")) & set(G.room_seeds(kind, "unseen", "full"))
        split = G.goal_split(kind)
        assert len(split["unseen"]) == G.UNSEEN_PER_KIND and not set(split["seen"]) & set(split["unseen"])
        assert set(split["seen"]) | set(split["unseen"]) == set(G.kind_categories(kind)) and split == G.goal_split(kind)
    kinds = {kind: set(G.kind_categories(kind)) for kind in G.ROOM_KINDS}
    assert "toaster" in kinds["kitchen"] and "bed" in kinds["bedroom"] and "toilet" not in kinds["kitchen"]
    assert "desk" not in kinds["bedroom"]  # a study's desk stands in a few bedrooms only: not a bedroom goal
    assert all(len(G.goal_split(k)["seen"]) >= 2 for k in G.ROOM_KINDS)
    every = {s for k in G.ROOM_KINDS for sp in G.SPLITS for s in G.room_seeds(k, sp, "full")}
    every |= {s for st in ("single", "multiple") for sp in G.SPLITS for s in G.house_seeds(st, sp, "paper")}
    assert min(every) >= 5000 and max(every) < 900_000  # above chapters 3-4's seeds, below SCENE PRIORS' corpus
    with pytest.raises(ValueError, match="kind must be one of"):
        G.room_seeds("garage", "seen", "paper")
    with pytest.raises(ValueError, match="split must be one of"):
        G.room_seeds("kitchen", "train", "paper")


def test_room_tasks_see_30_by_30_for_200_steps_and_only_their_goals():
    task = G.room_task("unseen", "unseen", "smoke")
    assert G.limits("rooms")["max_steps"] == 200 and G.limits("rooms")["max_low_steps"] == 10  # Table 5.7
    assert G.limits("houses")["max_steps"] == 1000 and G.limits("houses")["max_low_steps"] == 50
    assert task.max_steps == G.limits("rooms", "smoke")["max_steps"] == 20  # smoke: a tenth of the cap
    assert task.size == 30 and task.tables.channels.shape[-2:] == (30, 30)
    for t in task.tasks:
        kind = next(k for k in G.ROOM_KINDS if t.house.name.endswith(str(G.room_seeds(k, "unseen", "smoke")[0])))
        assert set(t.targets) <= set(G.goal_split(kind)["unseen"])
    single_seen, single_unseen = G.house_goal_split()["seen"], G.house_goal_split()["unseen"]
    assert len(single_unseen) == G.UNSEEN_HOUSE_GOALS and not set(single_seen) & set(single_unseen)
    assert not set(G.house_seeds("multiple", "seen", "paper")) & set(G.house_seeds("multiple", "unseen", "paper"))
