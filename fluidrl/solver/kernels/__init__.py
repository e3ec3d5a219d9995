"""Numba kernels over plain arrays: one module per method, no Python objects, no I/O.

Array layout (one simulation; batched arrays add a leading axis B). All fields carry one ghost
layer so stencils need no branches; index 1 is the first interior entry.

- ``u_face``  (ny + 2, nx + 3): x-velocity on x-faces, ``u_face[j, i]`` at x = (i - 1) dx, y = (j - 1/2) dx.
- ``v_face``  (ny + 3, nx + 2): y-velocity on y-faces, ``v_face[j, i]`` at x = (i - 1/2) dx, y = (j - 1) dx.
- cell fields (ny + 2, nx + 2): ``c[j, i]`` at x = (i - 1/2) dx, y = (j - 1/2) dx.
- face weights ``wx`` and ``wy`` are stored on the cell grid's shape (ny + 2, nx + 2):
  ``wx[j, i]`` is the open fraction of the x-face between cells (j, i - 1) and (j, i), i = 1..nx + 1;
  ``wy[j, i]`` that of the y-face between cells (j - 1, i) and (j, i), j = 1..ny + 1.

Velocities are m/s, positions m. Side codes: 0 left, 1 right, 2 bottom, 3 top.
"""

# Fast-math flags without 'nnan'/'ninf': blow-up detection must still see NaN and inf.
FASTMATH = {"nsz", "arcp", "contract", "afn", "reassoc"}

BOUNDARY_WALL = 0
BOUNDARY_OPEN = 1
BOUNDARY_PERIODIC = 2
