"""Solving the model (layer 2, docs/architecture.md): the explicit and implicit
integrators of the dissipative dynamics and the steady state (:mod:`.integrators`), the
linear stability of an equilibrium in its mirror sectors (:mod:`.sectors`), and the second
variation of the energy on the constraint manifold (:mod:`.second_variation`)."""
