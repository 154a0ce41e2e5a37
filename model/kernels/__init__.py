"""Compiled kernels (numba) for the hot paths, each the same algorithm as a NumPy reference
elsewhere in `model` that the tests compare it with (1e-12): the generic inverse kinematics'
Newton iteration (`ik`), a member's articulation, congruence and scatter into the Hessian and
the Schur-complement condensation, the Euler–Bernoulli member built in the assembly
(`condensation`), point motions (`motion`), the families' fast paths (`smg`, `delta`), the
stiffness indices (`indices`), the n lowest natural frequencies (`modal`), the SMG's workspace
volume (`workspace`) and its one pass over a population (`population`).

Compilation is cached on disk in a folder keyed on every kernel file (`_jit.cache_folder`: under
``NUMBA_CACHE_DIR``, next to these files, or in the user's cache); where no cache can be written
the kernels compile in memory, once per process.  ``SMG_KERNELS=numpy`` in the environment selects
the NumPy reference everywhere (for comparison and debugging).
"""

from ._jit import kernels_enabled

__all__ = ["kernels_enabled"]
