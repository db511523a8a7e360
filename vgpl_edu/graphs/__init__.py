"""Graphs of goals and actions: the Goals Relational Graph of chapter 5 (``grg``) and the
demonstration precedence graph of section 6.2 (``precedence``)."""
from .grg import GoalsRelationalGraph
from .precedence import build_precedence_graph, edge_precision_recall

__all__ = ["GoalsRelationalGraph", "build_precedence_graph", "edge_precision_recall"]
