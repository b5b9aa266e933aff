"""Numerical methods that know nothing of vesicles (layer 0, docs/architecture.md):
continuation of F(x, λ) = 0 with folds and branch points (:mod:`.continuation`, the engine;
:mod:`.branch`, what a run takes and returns; :mod:`.bordered`, the bordered linear
algebra), curves of special points in a second parameter (:mod:`.two_parameter`),
coloured finite-difference Jacobians of banded residuals (:mod:`.jacobian`), bordered
banded linear systems (:mod:`.banded`) and the BLAS threads of a computation
(:mod:`.threads`)."""
