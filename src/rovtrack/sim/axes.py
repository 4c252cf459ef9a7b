"""The paper's controlled components of an ``n``-DoF vector: ``x, y, z, psi`` / ``u, v, w, r``.

On 4 DoF they are the whole vector; on 6 DoF components 0, 1, 2 and 5 (docs/spec.md §8).
"""

from __future__ import annotations

from .._jit import law
from .layout import CONTROLLED, X_ETA, X_ETA4, X_NU, X_NU4


@law(inline="ir")
def controlled_axis(n, i):
    """Index in an ``n``-DoF vector of the controlled component ``i`` (x, y, z, psi)."""
    return i if (n == CONTROLLED or i < 3) else 5


@law(inline="ir")
def gather_controlled(n, x):
    """The controlled components (rows ``X_ETA4``, ``X_NU4``) of the state."""
    for i in range(CONTROLLED):
        a = controlled_axis(n, i)
        x[X_ETA4, i] = x[X_ETA, a]
        x[X_NU4, i] = x[X_NU, a]
