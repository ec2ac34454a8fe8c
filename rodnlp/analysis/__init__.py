"""What is computed from the model: forward solves and sweeps, continuation, the stable path,
stability and modes, sensitivities, bifurcations, and design (:mod:`.design`)."""
