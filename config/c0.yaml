# Spontaneous curvature c0 (Eq. 1) as the third axis of the phase diagrams: the paper's
# v grids and resolution (config/paper.yaml, N = 120) at c0 = -1, -0.5, 0, 0.5, 1, 1.5, 2,
# one branch job per (family, v, c0), the located and traced boundaries at each c0, the
# small multiples of Figs. 2b and 3c (one panel per c0) and the (c0, ell) and (c0, r)
# diagrams at v = 0.7 (c0_curves). Hundreds of jobs: run it on a cluster (docs/cluster.md,
# "Spontaneous curvature sweep": `snakemake --profile profiles/slurm --configfile
# config/c0.yaml`). Its c0 = 0 jobs are those of config/paper.yaml (same files, same
# params): a paper run's branch files are reused. Figs. 1, 2a, 2c, 3a, 3b and the impurity
# runs are the paper's (c0 = 0). Every key is described in config/README.md; a key this
# file leaves out takes the schema's default.
#
# What each family of jobs runs with this file (the schema's defaults and nulls resolved;
# `snakemake results/settings.json -j 1 --configfile config/c0.yaml` writes it,
# tests/test_config.py checks it):
# runs:
#   rod:              {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025},
#                      ell: {start: 2.0, stop: 7.0, step: 0.1}, inits: [symmetric, asymmetric],
#                      c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]}
#   ring:             {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025},
#                      r: {start: 0.02, stop: 1.4, step: 0.02}, inits: [prolate, oblate, asymmetric],
#                      c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]}
#   boundaries.rod:   {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025}}
#   boundaries.ring:  {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025}}
#   curves.rod:       {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025},
#                      v_start: 0.7, max_wall: 120.0}
#   curves.ring:      {N: 120, tol: 1.0e-8, v: {start: 0.5, stop: 0.95, step: 0.025},
#                      v_start: 0.7, max_wall: 120.0}
#   c0_curves.rod:    {N: 120, tol: 1.0e-8, v: 0.7, c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0],
#                      c0_start: 0.0, max_wall: 120.0}
#   c0_curves.ring:   {N: 120, tol: 1.0e-8, v: 0.7, c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0],
#                      c0_start: 0.0, max_wall: 120.0}
#   rod_figures.fig1: {N: 120, tol: 1.0e-8, ell: {start: 2.0, stop: 5.0, step: 0.1}}
#   rod_figures.fig2: {N: 120, tol: 1.0e-8, v: 0.7, ell: {start: 3.6, stop: 7.0, step: 0.1}}
#   ring_figures:     {N: 120, tol: 1.0e-8, v: 0.7, r: {start: 0.02, stop: 1.3, step: 0.02},
#                      extra_r: [1.305, 1.31, 1.315, 1.318]}
#   impurity:         {n: 120, rtol: 1.0e-3, t_end: 1.0, n_frames: 201, fig4_n: 64}
N: 120
tol: 1.0e-8

rod:
  v: [0.5, 0.525, 0.55, 0.575, 0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8, 0.825,
      0.85, 0.875, 0.9, 0.925, 0.95]
  ell: {start: 2.0, stop: 7.0, step: 0.1}
  inits: [symmetric, asymmetric]
  c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]

ring:
  v: [0.5, 0.525, 0.55, 0.575, 0.6, 0.625, 0.65, 0.675, 0.7, 0.725, 0.75, 0.775, 0.8, 0.825,
      0.85, 0.875, 0.9, 0.925, 0.95]
  r: {start: 0.02, stop: 1.4, step: 0.02}
  inits: [prolate, oblate, asymmetric]
  c0: [-1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0]

# phase boundaries located by continuation at each of the sweep's v, at the sweep's N = 120
boundaries:
  rod: {v: null, N: null, tol: null, max_wall: 600.0}
  ring: {v: null, N: null, tol: null, max_wall: 600.0}

# the same boundaries traced in v by two-parameter continuation over [0.5, 0.95], from
# v_start (null: 0.7), drawn as curves on Figs. 2b and 3c (the located points as markers);
# max_wall: seconds per curve
curves:
  rod: {v_start: null, max_wall: 120.0}
  ring: {v_start: null, max_wall: 120.0}

# the (c0, ell) and (c0, r) diagrams at v = 0.7: the boundaries traced in c0 over
# [-1, 2] from c0 = 0 and checked against the branch files of every c0 at v = 0.7
c0_curves:
  rod: {enabled: true, v: 0.7, c0_start: null, max_wall: 120.0}
  ring: {enabled: true, v: 0.7, c0_start: null, max_wall: 120.0}


dask:
  scheduler_address: null
  scheduler: threads
  workers: 1
  blas_threads: 1

typical_shapes:
  rod:
    - {v: 0.9, ell: 2.2}
    - {v: 0.7, ell: 3.5}
    - {v: 0.7, ell: 6.0, init: asymmetric}
    - {v: 0.85, ell: 6.0, init: symmetric}
    - {v: 0.55, ell: 4.5}
  ring:
    - {v: 0.7, r: 0.42, init: prolate}
    - {v: 0.7, r: 1.23, init: oblate}
    - {v: 0.9, r: 0.9}
    - {v: 0.55, r: 0.2}

figures:
  dpi: 200
  shape_size: 0.08

# Figs. 1-3 at the paper's N (the schema's settings otherwise)
rod_figures: {N: 120}
ring_figures: {N: 120}
# the runs of Figs. 5-9 at the paper's N (the schema's default is N = 64)
impurity: {n: 120, t_end: 1.0, n_frames: 201, fig4_n: 64}
