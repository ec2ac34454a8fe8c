"""The documented limits of rodnlp's inputs (docs/guide/limits.md).

Each is enforced with an :class:`rodnlp.InputError` that names the argument, so that a
typo (``--points 1000000000``) fails at once instead of running out of memory or time.
"""

from __future__ import annotations

__all__ = ["MAX_POINTS", "MAX_STARTS", "MAX_GRID", "MAX_TASKS", "MAX_EXPRESSION_LENGTH",
           "MAX_EXPRESSION_DEPTH", "MAX_LITERAL", "MAX_EXPONENT", "MIN_ROOT_STIFFNESS",
           "MAX_MODES", "MAX_INPUT_BYTES", "MAX_OPERATING_POINTS"]

MAX_POINTS = 100_000
"""Points of one sweep (C_Y or flow speed values), or of a branch."""
MAX_STARTS = 1_000
"""Starts of one design."""
MAX_OPERATING_POINTS = 100
"""Operating points of one design (each is a copy of the rod in the NLP: 2000 of them built for
minutes before the first iteration)."""
MAX_GRID = 10_000
"""Cells of a critical map (lam values x eta values)."""
MAX_TASKS = 100_000
"""Tasks (grid points) of one study."""
MAX_EXPRESSION_LENGTH = 2_000
"""Characters of one design objective or constraint expression."""
MAX_EXPRESSION_DEPTH = 60
"""Nesting depth of one expression (operators and calls)."""
MAX_LITERAL = 1e12
"""Largest magnitude of a number written in an expression."""
MAX_EXPONENT = 16.0
"""Largest constant exponent in an expression (``a ** 16``); larger ones overflow."""
MAX_INPUT_BYTES = 64 * 2 ** 20
"""Largest input file read (a study, design or specimen file, measurements): 64 MiB.  A path
to an endless source (/dev/zero, a FIFO nobody closes) is refused, not read into memory."""
MIN_ROOT_STIFFNESS = 1e-6
"""Smallest dimensionless root spring stiffness k_s L/(EI)_y (a softer root is no root)."""
MAX_MODES = 200
"""Modes of one eigenvalue solve."""
SINGULAR_RCOND = 1e-7
"""Below this reciprocal condition estimate of the condensed Jacobian a point is
reported as singular (fold or branch point) and its derivatives are withheld (NaN).
Calibration: regular points of R3 have rcond 1e-5 to 3e-3; at psi0 = 90 it falls
linearly to zero at the pitchfork (C_Y = 32.55), below 1e-7 within about 0.02 of it."""
