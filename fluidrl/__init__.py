"""fluidrl: fluid-directed rigid body control with deep reinforcement learning.

A reproduction of Pingchuan Ma, Yunsheng Tian, Zherong Pan, Bo Ren and Dinesh Manocha, "Fluid
Directed Rigid Body Control using Deep Reinforcement Learning", ACM Transactions on Graphics
37(4) (SIGGRAPH 2018). Subpackages, lowest layer first: ``log`` (Rerun and HDF5 writers, importing
nothing of fluidrl) and ``solver`` (the numba fluid solver), then ``scenes``, ``rl`` and ``bench``;
``fluidrl.app`` is the one module that reads Hydra configs. The layer rules are in the README and
``tests/test_layers.py``.
"""

__version__ = "0.1.0"

__citation__ = (
    'Pingchuan Ma, Yunsheng Tian, Zherong Pan, Bo Ren, Dinesh Manocha, "Fluid Directed Rigid Body Control '
    'using Deep Reinforcement Learning", ACM Transactions on Graphics 37(4), SIGGRAPH 2018'
)
"""The paper this package reproduces (also in ``CITATION.cff``)."""
