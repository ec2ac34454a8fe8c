"""Tools for checking rodnlp, not part of its public API: an independent scipy ``solve_bvp``
solver of the same rod (:mod:`.reference`) and the seeded fuzz campaign (:mod:`.campaign`)."""
