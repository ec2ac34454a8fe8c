"""The discretisation and the solvers of one point.

:mod:`.collocation` turns a model variant and a :class:`Discretisation` into the square
collocation system; :mod:`.newton` solves it by Newton's method with the collocation stages
condensed out; :mod:`.point` solves and verifies one point (and estimates its error);
:mod:`.search` holds the scalar searches (bisection, bracketed changes, golden section).
"""
