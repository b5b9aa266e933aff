# Default run: the phase diagrams of Secs. 3-4 on coarse grids (a few minutes on 2 cores:
# `snakemake -j 2`, which reads this file when no --configfile is given). Every key is
# described in config/README.md; a key this file leaves out takes the schema's default.
#
# What each family of jobs runs with this file (the schema's defaults and nulls resolved;
# `snakemake results/settings.json -j 1` writes it, tests/test_config.py checks it):
# runs:
#   rod:              {N: 96, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05},
#                      ell: {start: 2.0, stop: 6.0, step: 0.25}, inits: [symmetric, asymmetric]}
#   ring:             {N: 64, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05},
#                      r: {start: 0.05, stop: 1.4, step: 0.05}, inits: [prolate, oblate, asymmetric]}
#   boundaries.rod:   {N: 96, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05}}
#   boundaries.ring:  {N: 64, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05}}
#   curves.rod:       {N: 96, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05},
#                      v_start: 0.7, max_wall: 120.0}
#   curves.ring:      {N: 64, tol: 1.0e-8, v: {start: 0.6, stop: 0.95, step: 0.05},
#                      v_start: 0.7, max_wall: 120.0}
#   rod_figures.fig1: {N: 96, tol: 1.0e-8, ell: {start: 2.0, stop: 5.0, step: 0.1}}
#   rod_figures.fig2: {N: 96, tol: 1.0e-8, v: 0.7, ell: {start: 3.6, stop: 7.0, step: 0.1}}
#   ring_figures:     {N: 64, tol: 1.0e-8, v: 0.7, r: {start: 0.02, stop: 1.3, step: 0.02},
#                      extra_r: [1.305, 1.31, 1.315, 1.318]}
#   impurity:         {n: 64, rtol: 1.0e-3, t_end: 1.0, n_frames: 121, fig4_n: 32}
N: 64
tol: 1.0e-8

rod:
  v: [0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95]
  ell: {start: 2.0, stop: 6.0, step: 0.25}
  inits: [symmetric, asymmetric]
  # the coarsest N at which every rod state of this grid is resolved (at N = 64 five
  # Fig. 2b cells at v >= 0.9 are left undecided, at N = 80 three; bench/rod_labels.py)
  N: 96

ring:
  v: [0.6, 0.65, 0.7, 0.75, 0.8, 0.85, 0.9, 0.95]
  r: {start: 0.05, stop: 1.4, step: 0.05}
  inits: [prolate, oblate, asymmetric]

# phase boundaries located by continuation at each v, drawn as markers on the traced
# curves of Figs. 2b and 3c (null: the sweep's v and N, the top-level tol)
boundaries:
  rod: {v: null, N: null, tol: null, max_wall: 120.0}
  ring: {v: null, N: null, tol: null, max_wall: 120.0}

# the same boundaries traced in v by two-parameter continuation over the range of their
# volumes, from v_start (null: 0.7), drawn as curves on Figs. 2b and 3c (the located
# points as markers); max_wall: seconds per curve
curves:
  rod: {v_start: null, max_wall: 120.0}
  ring: {v_start: null, max_wall: 120.0}


dask:
  scheduler_address: null
  scheduler: threads
  workers: 1
  blas_threads: 1

typical_shapes:
  rod:
    - {v: 0.9, ell: 2.25}
    - {v: 0.7, ell: 3.5}
    - {v: 0.7, ell: 5.5, init: asymmetric}
    - {v: 0.85, ell: 5.5, init: symmetric}
  ring:
    - {v: 0.7, r: 0.45, init: prolate}
    - {v: 0.7, r: 1.2, init: oblate}
    - {v: 0.9, r: 0.9}

figures:
  dpi: 150
  shape_size: 0.09

# Figs. 1-9: the schema's defaults (rod figures at the rod sweep's N, ring figures at N)
rod_figures: {}
ring_figures: {}
impurity: {}
