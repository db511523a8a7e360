"""Did a method learn? Its training success over the first and the last tenth of its training, read
from the training record a trained model keeps (`CacheEntry.extra`), so that a table shows beside
each learned row whether the training itself improved (issue: a baseline must learn before it is
beaten).

The trainers keep one of four records; `training_success` reads each:

- ``success``: one bool per training episode, in episode order (chapter 4's approach policies,
  chapter 5.4's HRL / HRL-GRG and its low level): the share of successes among the first and the
  last tenth of the episodes.
- ``curve`` as rows ``(step, rate[, alpha])``: the success rate of the last 100 training episodes,
  a point every 100 vector steps (chapter 3's agents, chapter 5.4's DQN, A2C and SCENE PRIORS;
  `agents.hiem.curve_point`): the mean of the points in the last tenth of the curve (its points are
  equally spaced in steps). Its first tenth is not read (None): a point averages the episodes ended so
  far, up to 100, and early in training the episodes that have ended are the short ones, which
  succeeded (a failure runs to the training cap), so the first points read up to 1.0 whatever the
  policy does (measured on the shipped chapter 3 models: 1.0 in every one); the record does not keep
  how many episodes a point averages, which a fair first tenth would need.
- ``curve`` as windows ``{"steps", "SR", "episodes", ...}`` (chapter 2's A2C, `agents.a2c.
  learning_curve`): the training's steps cut into equal windows; the episode-weighted success rate
  of the windows in the first and the last tenth.
- ``returns`` (chapter 5's GoalGrid trainings): each episode's return; the grid pays 1 at the goal
  and nothing else, so an episode succeeded where its return is positive.

A supervised training (chapter 6.2's VLN agents: imitation of the shortest paths; the detector
and the segmentation network) has no success while it trains: its record has a ``loss`` per
update instead, and `training_loss` reads the first and the last tenth of it. Where the record also
keeps a ``phase`` per update (chapter 6.2: teacher forcing, then student forcing), the losses of two
phases are not on one scale (the student's targets follow its own sampled actions), so the tenths are
read within the last phase, the regime the model ends in, and `training_fields` names it. A phase
with a suffix (``student-extra``: the batches of chapter 6.2's extra object routes) is another data
set's loss: only the updates of the bare phase (the instruction routes every model trains on) are read.
"""
from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np

SHARE = 0.1
"""the share of training read at each end: its first and last tenth"""


def _ends(values: Sequence[float], share: float) -> tuple[float | None, float | None]:
    """The means of the first and the last `share` of `values` (at least one value each)."""
    if not 0 < share <= 0.5:
        raise ValueError(f"share must be in (0, 0.5]; got {share}")
    if len(values) == 0:
        return None, None
    k = max(1, round(len(values) * share))
    return float(np.mean(values[:k])), float(np.mean(values[-k:]))


def training_success(record: Mapping, share: float = SHARE) -> tuple[float | None, float | None]:
    """(success over the first `share` of training, over the last `share`) from a trained model's
    record (the module docstring lists the records read); (None, None) where nothing ended."""
    if "success" in record:
        return _ends([float(s) for s in record["success"]], share)
    if "returns" in record:
        return _ends([float(r > 0) for r in record["returns"]], share)
    curve = record.get("curve")
    if isinstance(curve, Mapping):
        sr, n = curve["SR"], curve["episodes"]
        if not len(sr) == len(n):
            raise ValueError("a windowed curve needs one 'SR' and one 'episodes' per window")
        k = max(1, round(len(sr) * share))

        def weighted(idx: range) -> float | None:
            got = [(sr[i], n[i]) for i in idx if sr[i] is not None and n[i]]
            total = sum(w for _, w in got)
            return float(sum(v * w for v, w in got) / total) if total else None

        return weighted(range(k)), weighted(range(len(sr) - k, len(sr)))
    if curve is not None:  # its first points count only the early-ended episodes (module docstring)
        return None, _ends([float(point[1]) for point in curve], share)[1]
    raise ValueError(f"no training success in a record with keys {sorted(record)}: "
                     "expected 'success', 'returns' or 'curve'")


def last_phase(record: Mapping) -> str | None:
    """The phase a supervised record ends in, without a data set's suffix (``student-extra`` ->
    ``student``); None where it keeps no phases."""
    phases = record.get("phase")
    return str(phases[-1]).split("-")[0] if phases is not None and len(phases) else None


def training_loss(record: Mapping, share: float = SHARE) -> tuple[float | None, float | None]:
    """(mean loss over the first `share` of a supervised training's updates, over the last), within its
    last phase where the record keeps one per update (`last_phase`)."""
    if "loss" not in record:
        raise ValueError(f"no training loss in a record with keys {sorted(record)}")
    loss = [float(v) for v in record["loss"]]
    phase = last_phase(record)
    if phase is not None:
        if len(record["phase"]) != len(loss):
            raise ValueError(f"a record with {len(loss)} losses and {len(record['phase'])} phases")
        loss = [v for v, p in zip(loss, record["phase"]) if str(p) == phase]
    return _ends(loss, share)


def training_fields(records: Sequence[Mapping | Sequence[Mapping]], digits: int = 4, share: float = SHARE) -> dict:
    """A learned row's training fields from its seeds' records (in seed order; an item may be a list
    of one seed's records, e.g. one per house, whose values are averaged): ``train_SR_first`` and
    ``train_SR_last`` (the means over the seeds of `training_success`) and their ``_seeds``; for
    supervised records (a ``loss``, no success), ``train_loss_first`` / ``train_loss_last``, and
    ``train_loss_phase`` where the records keep phases (the last one, whose updates are read)."""
    per_seed = [[r] if isinstance(r, Mapping) else list(r) for r in records]
    flat = [r for seed in per_seed for r in seed]
    supervised = bool(flat) and all("loss" in r and not {"success", "returns", "curve"} & set(r) for r in flat)
    name, read = ("train_loss", training_loss) if supervised else ("train_SR", training_success)
    out = {}
    for i, end in enumerate(("first", "last")):
        values = []
        for seed in per_seed:
            got = [v for v in (read(r, share)[i] for r in seed) if v is not None]
            values.append(float(np.mean(got)) if got else None)
        defined = [v for v in values if v is not None]
        out[f"{name}_{end}"] = round(float(np.mean(defined)), digits) if defined else None
        out[f"{name}_{end}_seeds"] = [None if v is None else round(v, digits) for v in values]
    phases = {last_phase(r) for r in flat} if supervised else {None}
    if phases != {None}:
        if len(phases) > 1:
            raise ValueError(f"the records end in different phases: {sorted(map(str, phases))}")
        out["train_loss_phase"] = phases.pop()
    return out


def training_tenths(record: Mapping, parts: int = 10) -> list[float | None]:
    """A training's learning curve at `parts` equal parts of it (tenths), from the records `training_success`
    reads: the share of successes among each part's episodes (``success``, ``returns``) or the mean of each
    part's points (``curve``, either form; the first part of a ``(step, rate)`` curve is biased upward: the
    module docstring); None for a part with nothing in it. Where a table says a baseline did not learn, this
    is the curve it shows."""
    check = int(parts)
    if check < 1:
        raise ValueError(f"parts must be positive; got {parts}")
    if "success" in record or "returns" in record:
        values = ([float(s) for s in record["success"]] if "success" in record
                  else [float(r > 0) for r in record["returns"]])
    else:
        curve = record.get("curve")
        if curve is None:
            raise ValueError(f"no training success in a record with keys {sorted(record)}")
        values = ([v for v in curve["SR"] if v is not None] if isinstance(curve, Mapping)
                  else [float(point[1]) for point in curve])
    n = len(values)
    bounds = [round(n * k / parts) for k in range(parts + 1)]
    return [float(np.mean(values[a:b])) if b > a else None for a, b in zip(bounds, bounds[1:])]
