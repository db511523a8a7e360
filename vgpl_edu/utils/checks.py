"""The argument checks of the equation functions, written once: shapes whose named sizes bind across
arguments, numbers in range, integer labels in range, values of a tensor in range.

Each check raises a ValueError (a TypeError for a wrong type) that names the argument, what was
given and what is expected, and never converts, copies or reorders its argument: a checked function
computes exactly what it computed before. They cost a few attribute reads each (`check_labels` and
`check_values_in` one min and one max), so the training loops' functions can afford them.

A shape spec is a tuple with one entry per dimension: an int is that size, a str a size named across
the arguments of one call (the first argument that has it binds it; every later one must agree),
None any size. E.g. `dims = check_shape("reward", reward, ("B",))`, then
`check_shape("q_next", q_next, ("B", "A"), dims)`.

torch is never imported here (the metrics of `vgpl_edu.evaluation` and the lattice do without it): an
argument can only be a tensor once torch has been imported by whoever made it.
"""
from __future__ import annotations

import numbers
import sys
from typing import Any

import numpy as np

Dim = int | str | None
ShapeSpec = tuple[Dim, ...]
Dims = dict[str, tuple[int, str]]
"""the sizes named so far in one call: name -> (size, the argument that bound it)"""

_TENSOR: type | None = None  # torch.Tensor, once torch is imported


def _torch() -> Any:
    return sys.modules.get("torch")


def is_tensor(x: Any) -> bool:
    """True for a torch tensor (without importing torch)."""
    global _TENSOR
    if _TENSOR is None:
        torch = _torch()
        if torch is None:
            return False
        _TENSOR = torch.Tensor
    return isinstance(x, _TENSOR)


def show_spec(spec: ShapeSpec) -> str:
    """("B", 4) -> "(B, 4)", ("B",) -> "(B,)", (None, 3) -> "(*, 3)"."""
    names = ["*" if d is None else str(d) for d in spec]
    return f"({names[0]},)" if len(names) == 1 else f"({', '.join(names)})"  # () -> "()"


def _kind_of(x: Any) -> str:
    """"bool", "integer", "floating" or "other" for a tensor's or an array's dtype."""
    dtype = x.dtype
    if is_tensor(x):
        if dtype == _torch().bool:
            return "bool"
        if dtype.is_floating_point:
            return "floating"
        return "other" if dtype.is_complex else "integer"
    if dtype == np.bool_:
        return "bool"
    if np.issubdtype(dtype, np.integer):
        return "integer"
    return "floating" if np.issubdtype(dtype, np.floating) else "other"


def check_shape(name: str, x: Any, spec: ShapeSpec, dims: Dims | None = None, *, kind: str | None = None,
                numpy: bool = True) -> Dims:
    """`x` is a torch tensor (or a numpy array, with `numpy`) of shape `spec`, its named sizes agreeing
    with those `dims` holds (bound by earlier arguments); `kind` ("bool", "integer", "floating") its
    dtype's kind where given. Returns `dims` with this argument's named sizes bound (a new dict if None)."""
    if dims is None:
        dims = {}
    if not ((numpy and isinstance(x, np.ndarray)) or is_tensor(x)):
        what = "a torch tensor or a numpy array" if numpy else "a torch tensor"
        raise TypeError(f"{name} must be {what} of shape {show_spec(spec)}, got {type(x).__name__}")
    shape = x.shape  # a tuple (torch.Size is one)
    ok = len(shape) == len(spec)
    if ok:
        for size, want in zip(shape, spec):
            if want is None:
                continue
            if isinstance(want, str):
                bound = dims.get(want)
                if bound is None:
                    dims[want] = (size, name)
                elif bound[0] != size:
                    ok = False
                    break
            elif size != want:
                ok = False
                break
    if not ok:
        sizes = [f"{d} = {dims[d][0]} (from {dims[d][1]})" for d in dict.fromkeys(spec)
                 if isinstance(d, str) and d in dims and dims[d][1] != name]
        where = f" with {', '.join(sizes)}" if sizes else ""
        raise ValueError(f"{name} must have shape {show_spec(spec)}{where}, got {tuple(shape)}")
    if kind is not None:
        check_kind(name, x, kind)
    return dims


def check_kind(name: str, x: Any, kind: str) -> None:
    """The tensor's or array's dtype is of `kind`: "bool", "integer" (not bool) or "floating"."""
    if _kind_of(x) != kind:
        raise ValueError(f"{name} must hold {kind} values (a {kind} dtype), got dtype {x.dtype}")


def check_number(name: str, value: Any) -> None:
    """`value` is a real number (an int, a float or a numpy scalar; not a bool)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")


def check_range(name: str, value: Any, low: float | None = None, high: float | None = None, *,
                low_open: bool = False, high_open: bool = False, what: str = "") -> None:
    """`value` is a real number in [low, high] (an end None: unbounded; `low_open` / `high_open`: that end
    excluded); `what` says what the number is, for the message (e.g. " (the discount)"). NaN never is."""
    if type(value) is not float:  # the common case skips the slower ABC test
        check_number(name, value)
    above = low is None or (value > low if low_open else value >= low)
    below = high is None or (value < high if high_open else value <= high)
    if not (above and below):  # a NaN fails both
        raise ValueError(f"{name} must be a number {_interval(low, high, low_open, high_open)}{what}, got {value!r}")


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    if high is None:
        return f"{'>' if low_open else '>='} {low:g}"
    if low is None:
        return f"{'<' if high_open else '<='} {high:g}"
    return f"in {'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


class NotAnIntError(TypeError, ValueError):
    """A value that should be an int is not one: a TypeError, and a ValueError (what the command line
    and the envs' callers catch as a bad value)."""


def is_int(value: Any) -> bool:
    """An int or a numpy integer; a bool is not one (`isinstance(True, int)` holds in Python)."""
    return type(value) is int or (isinstance(value, numbers.Integral) and not isinstance(value, (bool, np.bool_)))


def got(value: Any) -> str:
    """`value` for an error message, its type named when that is what is wrong."""
    if isinstance(value, (bool, np.bool_)):
        return f"{value!r} (a bool, not an int)"
    if isinstance(value, (int, np.integer, str)) or value is None:
        return repr(value)
    return f"{value!r} ({type(value).__name__})"


def check_int(name: str, value: Any, low: int | None = 1, high: int | None = None, what: str = "") -> int:
    """`value` as an int in low..high (an end None: unbounded; by default a positive int), else an error
    naming `name` (and `what` it is, e.g. " (the 5 of the goal rule)"): bools, floats and strings are
    not ints (`NotAnIntError`), numpy integers are; out of range is a ValueError."""
    integer = is_int(value)
    if integer and (low is None or value >= low) and (high is None or value <= high):
        return int(value)
    if high is None and low in (0, 1):
        kind = "a positive int" if low else "a non-negative int"
    else:
        kind = "an int" if low is None and high is None else f"an int >= {low}" if high is None else \
            f"an int <= {high}" if low is None else f"an int in {low}..{high}"
    raise (ValueError if integer else NotAnIntError)(f"{name} must be {kind}{what}; got {got(value)}")


def _size(x: Any) -> int:
    return x.numel() if is_tensor(x) else x.size


def _min_max(x: Any) -> tuple[Any, Any]:
    """The smallest and the largest value of a non-empty tensor or array (one pass for a tensor)."""
    if is_tensor(x):
        return _torch().aminmax(x.detach() if x.requires_grad else x)
    return x.min(), x.max()


def check_labels(name: str, labels: Any, n_classes: int) -> None:
    """`labels` (a tensor or an array) holds integer class ids in 0..n_classes - 1 (no float labels, which
    `.long()` would truncate, and none out of range)."""
    if _kind_of(labels) != "integer":
        raise ValueError(f"{name} must hold integer class ids in 0..{n_classes - 1}, got dtype {labels.dtype}")
    if _size(labels) == 0:
        return
    low, high = (int(v) for v in _min_max(labels))
    if low < 0 or high >= n_classes:
        raise ValueError(f"{name} must hold class ids in 0..{n_classes - 1}, got ids from {low} to {high}")


def check_values_in(name: str, x: Any, low: float, high: float, what: str = "") -> None:
    """Every value of the tensor or array `x` lies in [low, high] (a probability, a discount); NaN never does."""
    if _size(x) == 0:
        return
    lo, hi = (float(v) for v in _min_max(x))
    if not (lo >= low and hi <= high):  # a NaN fails both
        raise ValueError(f"{name} must hold values in [{low:g}, {high:g}]{what}, got values from {lo:g} to {hi:g}")


def check_binary(name: str, x: Any) -> None:
    """Every value of the tensor or array `x` is 0 or 1 (whatever its dtype)."""
    if _size(x) == 0 or bool(((x == 0) | (x == 1)).all()):
        return
    flat = x.detach().reshape(-1) if is_tensor(x) else x.reshape(-1)
    bad = flat[(flat != 0) & (flat != 1)]
    raise ValueError(f"{name} must hold 0 or 1 in every entry, got {bad[:3].tolist()}"
                     f"{' ...' if _size(bad) > 3 else ''} among them")
