"""Dynamics: the paper's simplified model, the plants (simplified, full closed-loop, MuJoCo),
the constrained integrator, payload, friction and encoders, and the model comparison."""
