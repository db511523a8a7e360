"""`python -m vgpl_edu tour --out DIR`: a headless tour of the world.

Writes a house's layout (JSON) and top-down map, the camera's RGB / semantic / depth views
from its start in four headings and three pitches, a target image, a shortest path to a goal
pose, the Random-vs-Oracle table (Table 3.1's reference rows) and notebook 00's animation of
Random and Oracle from the same start, as a GIF.
"""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from . import paths
from .budget import get_budget
from .experiments import reproduce, side_by_side, world_tour
from .utils.io import atomic_write_text


def _write_png(path: Path, rgb: np.ndarray, scale: int = 1) -> None:
    if scale > 1:
        rgb = cv2.resize(rgb, None, fx=scale, fy=scale, interpolation=cv2.INTER_NEAREST)
    tmp = path.with_suffix(".tmp.png")
    if not cv2.imwrite(str(tmp), np.ascontiguousarray(rgb[..., ::-1])):
        raise OSError(f"could not write {path}")
    tmp.replace(path)


def tour(out: str | Path, house_seed: int = 0, target: str = "tv", budget: str | None = None) -> dict:
    """Write the tour's files into `out`; returns {name: path} and the table."""
    from .world import CameraConfig, Scene, generate_house, render, target_image
    from .world.draw import colorize_depth, colorize_semantic, top_down
    from .world.lattice import Lattice, build_pose_table

    from .utils.checks import check_int
    from .world.catalog import CATEGORY_NAMES

    budget = get_budget(budget)
    check_int("house", house_seed, 0, what=" (a house seed)")
    if not isinstance(target, str) or target not in CATEGORY_NAMES:
        raise ValueError(f"target must be a category of the catalog (e.g. 'tv', 'sofa', 'bed'); got {target!r}")
    out = paths.check_writable(out, "the tour's folder", "give --out a folder you can write to")
    house = generate_house(house_seed)
    if target not in house.categories:
        raise ValueError(f"house {house_seed} has no {target!r}; its categories: {', '.join(house.categories)}")
    files = {}
    house.save(out / "house.json")
    files["layout"] = out / "house.json"

    lattice = Lattice(house, "search8")
    table = build_pose_table(lattice, keep_images=False)
    goals = table.goal_poses(target)
    path, _ = lattice.shortest_path(lattice.start, goals)
    start = lattice.poses[lattice.start]
    img = top_down(house, (start.x, start.y, start.heading), [tuple(lattice.xy[i]) for i in path],
                   goals=[tuple(lattice.xy[i]) for i in goals], highlight=target)
    _write_png(out / "house_map.png", img)
    files["map"] = out / "house_map.png"

    cfg, scene = CameraConfig(), Scene.from_house(house)
    rows = []
    for pitches in ([0.0] * 4, [-30.0, 0.0, 30.0]):
        n = len(pitches)
        theta = np.arange(n) * np.pi / 2 if n == 4 else np.full(n, start.heading * np.pi / 2)
        frame = render(scene, cfg, np.full(n, start.x), np.full(n, start.y), theta, np.radians(pitches))
        strip = [np.concatenate([frame["rgb"][i], colorize_semantic(frame["semantic"][i]),
                                 colorize_depth(frame["depth"][i], cfg.max_depth)], axis=0) for i in range(n)]
        rows.append(np.concatenate(strip + [np.full_like(strip[0], 255)] * (4 - n), axis=1))
    _write_png(out / "camera_views.png", np.concatenate(rows, axis=0), scale=3)
    files["views"] = out / "camera_views.png"
    _write_png(out / "target_image.png", target_image(target, 9999, cfg), scale=3)
    files["target_image"] = out / "target_image.png"

    # notebook 00's animation: Random and Oracle from the same start, every few steps
    import gymnasium as gym

    from .budget import pick
    from .plotting import animate_episode, save_animation

    env = gym.make("vgpl/ObjectSearch-v0", house=house, backend="tabulated")
    watched = target if target in env.unwrapped.ctx.searchable else env.unwrapped.ctx.searchable[0]
    env = gym.make("vgpl/ObjectSearch-v0", house=house, target=watched, backend="tabulated")
    cap, stride = pick(smoke=30, lesson=500, paper=500, budget=budget), pick(smoke=3, lesson=5, paper=5, budget=budget)
    watch = world_tour.watch_random_and_oracle(env, max_steps=cap)
    anim = animate_episode(watch, stride=stride, title=f"find the {watched}", dpi=60)
    save_animation(anim, out / "random_vs_oracle.gif")
    import matplotlib.pyplot as plt

    plt.close(anim._fig)
    files["animation"] = out / "random_vs_oracle.gif"
    steps = {name: len(recs) - 1 for name, recs in watch.items()}

    result = reproduce("table3.1-baselines", budget, out_dir=out)
    text = str(side_by_side(result, ("SR", "AS", "MS", "SPL", "AR")))
    atomic_write_text(out / "random_vs_oracle.txt", text + "\n")
    files["table"] = out / "random_vs_oracle.txt"
    return {"files": {k: str(v) for k, v in files.items()}, "table": text, "target": target,
            "shortest_path_steps": len(path) - 1, "poses": len(lattice), "animation_steps": steps}
