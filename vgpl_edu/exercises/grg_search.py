"""Exercise of notebook 04b (object search with HRL-GRG against SCENE PRIORS): one graph convolution.

A checker never raises on a wrong answer: it prints the first case that fails and returns False;
it prints "correct" and returns True when every case matches the library. A function that still
raises NotImplementedError gets a hint; a `student_fn` that is not callable is a TypeError.
"""
from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch

from ..agents.scene_priors import normalized_adjacency
from .world_tour import _call, _require_callable


def reference_gcn_layer(adjacency: np.ndarray, h: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Kipf and Welling's H' = A_hat H W, A_hat = D^-1/2 (A + I) D^-1/2 (D the degrees of A + I)."""
    return normalized_adjacency(adjacency).numpy().astype(np.float64) @ h @ w


def _cases() -> list[tuple[str, tuple]]:
    path = np.array([[0, 1, 0], [1, 0, 1], [0, 1, 0]], float)  # 0 - 1 - 2
    cases = [("three nodes on a path, identity features and weights", (path, np.eye(3), np.eye(3))),
             ("no edges: each node keeps its own features", (np.zeros((2, 2)), np.array([[1.0, 2.0], [3.0, 4.0]]),
                                                              np.eye(2)))]
    rng = np.random.default_rng(57)
    for i in range(3):
        k, f_in, f_out = int(rng.integers(3, 7)), int(rng.integers(1, 5)), int(rng.integers(1, 4))
        a = np.triu(rng.random((k, k)) < 0.4, 1).astype(float)
        cases.append((f"random graph {i + 1} ({k} nodes, {f_in} -> {f_out} features)",
                      (a + a.T, rng.normal(size=(k, f_in)), rng.normal(size=(f_in, f_out)))))
    return cases


def check_gcn_layer(student_fn: Callable) -> bool:
    """Check `student_fn(adjacency, h, w)` ((K, K) 0/1 symmetric, (K, F_in), (F_in, F_out) numpy arrays)
    against one graph convolution H' = D^-1/2 (A + I) D^-1/2 H W (no bias, no activation)."""
    _require_callable(student_fn, "check_gcn_layer")
    for case, args in _cases():
        ok, got = _call(student_fn, tuple(np.copy(a) for a in args), {}, case)
        if not ok:
            return False
        expected = reference_gcn_layer(*args)
        value = np.asarray(got.detach() if isinstance(got, torch.Tensor) else got, dtype=np.float64)
        if value.shape != expected.shape:
            print(f"wrong on case {case!r}: expected shape {expected.shape}, got {value.shape}")
            return False
        if not np.allclose(value, expected, atol=1e-5):
            hint = next((f"\nwhat is wrong: {why}" for why, wrong in _variants(*args).items()
                         if np.allclose(value, wrong, atol=1e-5) and not np.allclose(expected, wrong, atol=1e-5)), "")
            print(f"wrong on case {case!r}: expected\n{np.round(expected, 4)}\ngot\n{np.round(value, 4)}{hint}")
            return False
    print(f"correct: one graph convolution matches on {len(_cases())} cases")
    return True


def _no_self_loops(adjacency, h, w) -> np.ndarray:
    d = adjacency.sum(axis=1)
    inv = np.where(d > 0, 1.0 / np.sqrt(np.maximum(d, 1e-12)), 0.0)
    return (inv[:, None] * adjacency * inv[None, :]) @ h @ w


def _variants(adjacency, h, w) -> dict[str, np.ndarray]:
    """Common wrong versions of one graph convolution: {what is wrong: the output it gives}."""
    a = np.asarray(adjacency, dtype=np.float64)
    a_loop = a + np.eye(len(a))
    d_loop = a_loop.sum(axis=1)
    d_a = a.sum(axis=1)
    inv_a = np.where(d_a > 0, 1.0 / np.sqrt(np.maximum(d_a, 1e-12)), 0.0)
    return {
        "the self-loops are missing: A_hat = D^-1/2 (A + I) D^-1/2 adds I so that each node keeps its own "
        "features; yours normalises A alone": _no_self_loops(a, h, w),
        "the normalisation is missing: your output is (A + I) H W; Kipf and Welling scale it by D^-1/2 on both "
        "sides (D: the degrees of A + I)": a_loop @ h @ w,
        "the normalisation is one-sided: your output is D^-1 (A + I) H W (a mean over each node's neighbours); "
        "Kipf and Welling's is symmetric, D^-1/2 (A + I) D^-1/2": (a_loop / d_loop[:, None]) @ h @ w,
        "the degrees are those of A, not of A + I: D counts the self-loop too": (inv_a[:, None] * a_loop
                                                                                  * inv_a[None, :]) @ h @ w,
    }
