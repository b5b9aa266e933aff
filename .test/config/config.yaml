# The test config: a tiny run for CI and the workflow tests (tests/test_workflow.py), two
# volumes, a handful of grid points, small N (two to three minutes on 2 cores). As in the
# snakemake-workflows template it lives in .test/: `snakemake -j 2 --directory .test` runs
# it (results in .test/results), as does `snakemake -j 2 --configfile .test/config/config.yaml`.
# Every key is described in config/README.md; a key left out takes the schema's default.
#
# What each family of jobs runs with this file (the schema's defaults and nulls resolved;
# `snakemake results/settings.json -j 1 --directory .test` writes it, tests/test_config.py
# checks it):
# runs:
#   rod:              {N: 36, tol: 1.0e-7, v: [0.7, 0.85], ell: {start: 2.5, stop: 4.5, step: 1.0},
#                      inits: [symmetric, asymmetric]}
#   ring:             {N: 32, tol: 1.0e-7, v: [0.7, 0.85], r: {start: 0.4, stop: 1.2, step: 0.4},
#                      inits: [prolate, oblate, asymmetric]}
#   boundaries.rod:   {N: 36, tol: 1.0e-7, v: [0.7, 0.85]}
#   boundaries.ring:  {N: 32, tol: 1.0e-7, v: [0.7, 0.85]}
#   curves.rod:       {N: 36, tol: 1.0e-7, v: [0.7, 0.85], v_start: 0.7, max_wall: 900.0}
#   curves.ring:      {N: 32, tol: 1.0e-7, v: [0.7, 0.85], v_start: 0.7, max_wall: 900.0}
#   rod_figures.fig1: {N: 36, tol: 1.0e-7, ell: {start: 2.0, stop: 4.0, step: 1.0}}
#   rod_figures.fig2: {N: 36, tol: 1.0e-7, v: 0.7, ell: {start: 4.0, stop: 5.0, step: 0.5}}
#   ring_figures:     {N: 32, tol: 1.0e-7, v: 0.7, r: {start: 0.4, stop: 1.2, step: 0.4},
#                      extra_r: []}
#   impurity:         {n: 24, rtol: 1.0e-3, t_end: 0.02, n_frames: 11, fig4_n: 0}
N: 32
tol: 1.0e-7

rod:
  v: [0.7, 0.85]
  ell: {start: 2.5, stop: 4.5, step: 1.0}
  inits: [symmetric, asymmetric]
  N: 36  # a sweep's own N (the ring's is the top-level one)

ring:
  v: [0.7, 0.85]
  r: {start: 0.4, stop: 1.2, step: 0.4}
  inits: [prolate, oblate, asymmetric]

# located boundaries at the sweep's two volumes
boundaries:
  rod: {v: null, N: null, tol: null, max_wall: 900.0}
  ring: {v: null, N: null, tol: null, max_wall: 900.0}

# the same boundaries traced in v between the two volumes, from v_start (null: 0.7)
curves:
  rod: {v_start: null, max_wall: 900.0}
  ring: {v_start: null, max_wall: 900.0}


dask:
  scheduler_address: null
  scheduler: threads
  workers: 1
  blas_threads: 1

typical_shapes:
  rod:
    - {v: 0.7, ell: 3.5}
  ring:
    - {v: 0.7, r: 0.4}

figures:
  dpi: 80
  shape_size: 0.1

# coarse Figs. 1, 2a, 2c
rod_figures:
  N: 36  # the rod sweep's N, so that Fig. 2a reads its located boundaries
  fig1: {ell: {start: 2.0, stop: 4.0, step: 1.0}, insets: [3.0]}
  fig2: {ell: {start: 4.0, stop: 5.0, step: 0.5}, insets: [4.5]}

# a coarse Fig. 3a/3b
ring_figures:
  v: 0.7
  r: {start: 0.4, stop: 1.2, step: 0.4}
  extra_r: []
  insets:
    - {init: prolate, r: 0.4}

# short impurity runs
impurity:
  n: 24
  t_end: 0.02
  n_frames: 11
  fig4_n: 0
  max_wall: 120.0
