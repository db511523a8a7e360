"""Human demonstrations of section 6.2: tasks with a true partial order, a scripted demonstrator.

(Groundwork: the tabletop rendering, the perception modules and the graph-driven policy of
issue 4 build on these.)
"""
from .demonstrator import Demonstration, demonstrate, sample_order
from .tasks import SALAD, STACKING, TASKS, Step, Task, get_task

__all__ = ["Demonstration", "SALAD", "STACKING", "Step", "TASKS", "Task", "demonstrate", "get_task", "sample_order"]
