"""Agents: one module per algorithm. `baselines` holds the Random and Oracle policies."""
from .baselines import OraclePolicy, RandomPolicy

__all__ = ["OraclePolicy", "RandomPolicy"]
