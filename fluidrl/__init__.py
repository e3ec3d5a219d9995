"""fluidrl: fluid-directed rigid body control with deep reinforcement learning.

A reproduction (and improvement) of Ma, Tian, Lau, Matusik and Lin, "Fluid Directed Rigid Body
Control using Deep Reinforcement Learning", SIGGRAPH 2018. Subpackages, lowest layer first:
``solver`` (numba fluid solver), ``scenes``, ``rl``, ``sweep``, ``bench``; ``log`` (Rerun and HDF5
writers) may be used by any of them. ``fluidrl.app`` is the one module that reads Hydra configs.
"""

__version__ = "0.1.0"
