"""An episode as an animation (every chapter's notebook): the map with the path so far beside the
first-person views, shown inline (`animation_html`) or saved as a GIF (`save_animation`)."""
from __future__ import annotations

import math
from collections.abc import Mapping, Sequence

import numpy as np

from .common import hide_ticks


def _episodes(records) -> list[tuple[str, list]]:
    """[(name, records)] from one episode (a sequence of `playback.StepRecord`) or a {name: episode} dict."""
    named = [(str(k), list(v)) for k, v in records.items()] if isinstance(records, Mapping) else [("", list(records))]
    if not named:
        raise ValueError("records: no episode to animate; give a list of StepRecord or a {name: list} dict")
    for name, recs in named:
        if not recs:
            raise ValueError(f"records{f' {name!r}' if name else ''}: an empty episode; it needs at least its start")
        if not all(hasattr(r, "map") and hasattr(r, "views") for r in recs):
            raise TypeError("records: expected vgpl_edu.playback.StepRecord items (from house_records, "
                            "grid_records, route_records or run_records)")
    return named


def animate_episode(records, *, keys: Sequence[str] | None = None, stride: int = 1, max_frames: int | None = None,
                    fps: float = 4.0, title: str | None = None, panel_size: float = 2.2, dpi: int = 72):
    """An episode as a matplotlib animation: the map with the path so far, the first-person images
    beside it, the step, action, reward, Phi and goal test above the map, the option or sub-goal
    and the GRG path under it.

    records: one episode (a list of `vgpl_edu.playback.StepRecord`, start first) or a {name:
    episode} dict shown side by side (an agent beside its baseline, from the same start); a
    shorter episode holds its last frame. Frame i shows step i * stride of each episode, and the
    last frame its last step, so with stride 1 there is one frame per step. max_frames raises the
    stride as far as needed to stay within that many frames (to_jshtml costs about 0.1 s a frame);
    a stride above 1 is named in the title. keys: the views to show (default: every view of the
    first record). Show it inline with `animation_html(anim)` (`to_jshtml`, no ffmpeg) and save a
    GIF with `save_animation(anim, path)`. Returns the `matplotlib.animation.FuncAnimation`, with
    `frame_count` and `stride` set.
    """
    import matplotlib.pyplot as plt
    from matplotlib.animation import FuncAnimation

    from ..playback import VIEW_TITLES, map_image

    if not isinstance(stride, (int, np.integer)) or stride < 1:
        raise ValueError(f"stride must be a positive int; got {stride!r}")
    episodes = _episodes(records)
    longest = max(len(r) for _, r in episodes)
    if max_frames is not None:
        if not isinstance(max_frames, (int, np.integer)) or max_frames < 2:
            raise ValueError(f"max_frames must be an int >= 2; got {max_frames!r}")
        stride = max(stride, math.ceil((longest - 1) / (max_frames - 1)))
    keys = list(keys) if keys is not None else list(episodes[0][1][0].views)
    for name, recs in episodes:
        missing = [k for k in keys if k not in recs[0].views]
        if missing:
            raise ValueError(f"episode {name!r} has no view {', '.join(missing)}; it has {', '.join(recs[0].views)}")
    frames = -(-(longest - 1) // stride) + 1  # the last step always gets a frame
    cols, nv = len(episodes), max(len(keys), 1)
    # per episode: the map on the left, the views stacked on its right (as the envs' render())
    height = max(nv, 2) * panel_size * 0.8 + 0.9
    first_map, first_view = map_image(episodes[0][1], 0), episodes[0][1][0].views[keys[0]] if keys else None
    map_w = (height - 0.9) * first_map.shape[1] / first_map.shape[0]
    view_w = ((height - 0.9) / nv * 0.8 * first_view.shape[1] / first_view.shape[0]) if keys else 0.5
    fig = plt.figure(figsize=(cols * (map_w + view_w) + 0.3 * (cols - 1), height), dpi=dpi)
    ratios = [map_w, view_w] * cols
    grid = fig.add_gridspec(nv, 2 * cols, width_ratios=ratios, hspace=0.3, wspace=0.06,
                            left=0.01, right=0.99, bottom=0.08, top=0.86 if (title or stride > 1) else 0.9)
    artists = []
    for c, (name, recs) in enumerate(episodes):
        ax_map = fig.add_subplot(grid[:, 2 * c])
        im_map = ax_map.imshow(map_image(recs, 0), interpolation="nearest")
        view_ims = []
        for j, k in enumerate(keys):
            ax = fig.add_subplot(grid[j, 2 * c + 1])
            view_ims.append(ax.imshow(recs[0].views[k], interpolation="nearest"))
            ax.set_title(VIEW_TITLES.get(k, k), fontsize=7, pad=2)
            hide_ticks(ax)
        hide_ticks(ax_map)
        head = ax_map.set_title("", fontsize=8)
        sub = ax_map.text(0.5, -0.01, "", transform=ax_map.transAxes, ha="center", va="top", fontsize=7, wrap=True)
        artists.append((name, recs, im_map, view_ims, head, sub))
    if title or stride > 1:
        fig.suptitle((title or "") + (f" (every {stride} steps)" if stride > 1 else ""), fontsize=9)

    def update(i: int):
        out = []
        for name, recs, im_map, view_ims, head, sub in artists:
            t = min(i * stride, len(recs) - 1)
            r = recs[t]
            im_map.set_data(map_image(recs, t))
            for im, k in zip(view_ims, keys):
                im.set_data(r.views[k])
            done = " (ended)" if t == len(recs) - 1 and i * stride > t else ""
            head.set_text((f"{name}\n" if name else "") + r.caption() + done)
            sub.set_text(r.detail())
            out += [im_map, *view_ims, head, sub]
        return out

    update(0)
    anim = FuncAnimation(fig, update, frames=frames, interval=1000.0 / fps, blit=False)
    anim.frame_count, anim.stride = frames, stride  # FuncAnimation keeps neither
    return anim


def animation_html(anim, embed_limit_mb: float = 40.0, progress: bool | None = None):
    """The animation as inline HTML for a notebook (what `to_jshtml` writes: play, step and loop
    buttons, no ffmpeg), its figure closed so that no still copy is shown as well. progress: one bar
    over the frames while they are drawn (None: unless `budget.is_quiet()`, so none at smoke)."""
    import tempfile
    from pathlib import Path

    import matplotlib
    import matplotlib.pyplot as plt
    from IPython.display import HTML
    from matplotlib.animation import HTMLWriter
    from tqdm.auto import tqdm

    from ..budget import is_quiet

    show = not is_quiet() if progress is None else progress
    with matplotlib.rc_context({"animation.embed_limit": embed_limit_mb}), tempfile.TemporaryDirectory() as tmp, \
            tqdm(desc="drawing the animation", unit="frame", disable=not show, mininterval=1.0) as bar:
        def drawn(frame: int, frames: int | None) -> None:
            bar.total = frames
            bar.update(1)

        path = Path(tmp, "animation.html")  # Animation.to_jshtml's steps, with a progress callback
        anim.save(str(path), writer=HTMLWriter(fps=1000.0 / anim._interval, embed_frames=True, default_mode="once"),
                  progress_callback=drawn)
        html = path.read_text()
    plt.close(anim._fig)
    return HTML(html)


def save_animation(anim, path, fps: float | None = None):
    """Save the animation as a GIF (Pillow, which matplotlib needs anyway): written to a temporary
    file first, so a failed save leaves nothing half-written. Returns the path.

    An animation of `animate_episode` is drawn once per frame straight into Pillow (matplotlib's
    own writer draws every frame twice); any other animation goes through `PillowWriter`."""
    from pathlib import Path

    from matplotlib.animation import PillowWriter
    from PIL import Image

    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ValueError(f"save_animation writes GIF files; got {path.name!r} (name it .gif)")
    path.parent.mkdir(parents=True, exist_ok=True)
    fps = fps if fps is not None else 1000.0 / anim._interval
    tmp = path.with_name(path.stem + ".tmp.gif")
    try:
        count = getattr(anim, "frame_count", None)
        if count is None:
            anim.save(str(tmp), writer=PillowWriter(fps=fps))
        else:
            fig, frames = anim._fig, []
            for i in range(count):
                anim._func(i)
                fig.canvas.draw()
                frames.append(Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3]).quantize(
                    colors=255, method=Image.Quantize.MEDIANCUT))
            frames[0].save(tmp, save_all=True, append_images=frames[1:], duration=int(round(1000 / fps)), loop=0)
            anim._draw_was_started = True  # drawn: no "deleted without rendering" warning
        tmp.replace(path)
    finally:
        tmp.unlink(missing_ok=True)
    return path
