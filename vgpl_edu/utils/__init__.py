"""Small shared machinery: seeding, torch threads, atomic result files and provenance (``io``),
the model cache (``checkpoint``).

Light on purpose: importing ``vgpl_edu.utils`` imports neither torch nor the cache; import
``vgpl_edu.utils.checkpoint`` for ``ModelCache`` and the checkpoint functions.
"""
from .seeding import seed_everything
from .threads import TorchThreads

__all__ = ["TorchThreads", "seed_everything"]
