"""Graphs over goals: the Goals Relational Graph of chapter 5 (``grg``)."""
from .grg import GoalsRelationalGraph

__all__ = ["GoalsRelationalGraph"]
