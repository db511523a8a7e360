"""How many threads torch uses, set for one block or one function."""

from __future__ import annotations

from contextlib import ContextDecorator


class TorchThreads(ContextDecorator):
    """``torch.set_num_threads(n)`` inside the block, the previous count restored on exit.

    1 is the fastest for this package's small networks on 2 cores. A context manager
    (``with TorchThreads(1): ...``) and a decorator (``@TorchThreads(1)`` on a function).
    torch is imported on entry, so importing this module does not import it.

    ``TorchThreads.cap``, where set, bounds every block's count: a validity probe sets it to its
    own thread count (`vgpl_edu.utils.validity.run_probe`), so that a trainer that asks for 2
    threads runs the probe on 1 like every other.
    """

    cap: int | None = None

    def __init__(self, n: int = 1) -> None:
        if int(n) < 1:
            raise ValueError(f"n (threads) must be a positive int; got {n!r}")
        self.n = int(n)
        self._prev: list[int] = []  # a stack, so one instance may be re-entered (recursion)

    def __enter__(self) -> TorchThreads:
        import torch

        self._prev.append(torch.get_num_threads())
        torch.set_num_threads(self.n if self.cap is None else min(self.n, self.cap))
        return self

    def __exit__(self, *exc: object) -> None:
        import torch

        torch.set_num_threads(self._prev.pop())
