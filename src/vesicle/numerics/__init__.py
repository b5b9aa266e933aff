"""Layer 0, the numerics that know nothing of vesicles: banded matrices (banded), sparse
Jacobians by coloured differences (jacobian), one-parameter continuation (continuation, with
the records of a run in branch and the bordered linear algebra in bordered), two-parameter
continuation (two_parameter) and the BLAS/OpenMP thread limit (threads)."""
