$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Configuration of the vesicle workflow (Shibuya, Saito and Hyuga 2000). Units are the
  paper's: lengths in R0 (area 4 pi R0^2), energy in 8 pi kappa, force F R0/(4 pi kappa),
  pressure P R0^3/kappa. Every key has a default; an unknown key is an error.
type: object
additionalProperties: false

$defs:
  grid:
    description: >-
      Values of a control parameter: an increasing list, or {start, stop, step} with stop
      included when it falls on the grid.
    oneOf:
      - type: array
        items: {type: number}
        minItems: 1
      - type: object
        additionalProperties: false
        required: [start, stop, step]
        properties:
          start: {type: number, description: first value}
          stop: {type: number, description: last value (included if on the grid)}
          step: {type: number, exclusiveMinimum: 0, description: spacing}
  volumes:
    description: Reduced volumes v = V/(4 pi R0^3/3); one job (one file) per value.
    type: array
    items: {type: number, exclusiveMinimum: 0, maximum: 1}
    minItems: 1
    uniqueItems: true

  boundaries:
    type: object
    additionalProperties: false
    description: Where and how the boundaries of one family are located.
    properties:
      v:
        description: >-
          Reduced volumes, one job (one file) each; null: the v of the family's sweep.
        oneOf:
          - {type: "null"}
          - {$ref: "#/$defs/volumes"}
        default: null
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        default: null
        description: Grid intervals of the branches (null - the top-level N).
      tol:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1.0e-3
        default: null
        description: Tolerance of the branch points (null - the top-level tol).
      max_wall:
        type: number
        exclusiveMinimum: 0
        default: 300.0
        description: Wall-clock budget of the continuation of one branch, in seconds.

properties:
  N:
    type: integer
    minimum: 16
    multipleOf: 2
    default: 48
    description: Number of grid intervals along the meridian (the paper used 120).
  tol:
    type: number
    exclusiveMinimum: 0
    maximum: 1.0e-3
    default: 1.0e-8
    description: >-
      Steady-state tolerance on max |v_n| (raised to the round-off floor at large N).
  max_wall_per_point:
    type: number
    exclusiveMinimum: 0
    default: 60.0
    description: Wall-clock budget of one point of a branch, in seconds.

  rod:
    type: object
    additionalProperties: false
    default: {}
    description: Rod sweep (Sec. 3, Fig. 2b); one branch per (v, init), continued in ell.
    properties:
      v:
        $ref: "#/$defs/volumes"
        default: [0.6, 0.7, 0.8, 0.9]
        description: Reduced volumes of the rod sweep; one job (one file) per value.
      ell:
        $ref: "#/$defs/grid"
        default: {start: 2.0, stop: 6.0, step: 0.25}
        description: Rod lengths ell (pole separation), in R0.
      inits:
        type: array
        items: {enum: [symmetric, asymmetric]}
        minItems: 1
        uniqueItems: true
        default: [symmetric, asymmetric]
        description: Initial shapes; each gives one branch per v.
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        default: null
        description: Grid intervals of this sweep (null - the top-level N).

  ring:
    type: object
    additionalProperties: false
    default: {}
    description: Ring sweep (Sec. 4, Fig. 3c); one branch per (v, init), continued in r.
    properties:
      v:
        $ref: "#/$defs/volumes"
        default: [0.6, 0.7, 0.8, 0.9]
        description: Reduced volumes of the ring sweep; one job (one file) per value.
      r:
        $ref: "#/$defs/grid"
        default: {start: 0.05, stop: 1.40, step: 0.05}
        description: >-
          Ring radii, in R0; values outside the geometric limits [r_min(v), r_max(v)] are
          not computed and are recorded as infeasible.
      inits:
        type: array
        items: {enum: [prolate, oblate]}
        minItems: 1
        uniqueItems: true
        default: [prolate, oblate]
        description: Initial shapes; each branch is followed up and down in r.
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        default: null
        description: Grid intervals of this sweep (null - the top-level N).

  boundaries:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Phase boundaries located at each v by continuation on whole branches
      (vesicle.boundary_curves), drawn as curves on Figs. 2b and 3c; one job per (family, v).
    properties:
      rod: {$ref: "#/$defs/boundaries", default: {}}
      ring: {$ref: "#/$defs/boundaries", default: {}}

  phase:
    type: object
    additionalProperties: false
    default: {}
    description: Reading the phase diagrams off the sweeps.
    properties:
      force_zero_tol:
        type: number
        minimum: 0
        default: 1.0e-4
        description: >-
          A force f = F R0/(4 pi kappa) above this counts as f > 0 (the f = 0 boundary of
          Fig. 2b is the first rod length with f above it).

  dask:
    type: object
    additionalProperties: false
    default: {}
    description: How the branches of one job are run.
    properties:
      scheduler_address:
        type: [string, "null"]
        default: null
        description: >-
          Address of a dask.distributed scheduler (tcp://host:8786); null runs on the
          local scheduler inside the job.
      scheduler:
        enum: [threads, processes, synchronous]
        default: threads
        description: Local Dask scheduler (ignored with scheduler_address).
      workers:
        type: integer
        minimum: 1
        default: 1
        description: >-
          Local Dask workers per job; the job reserves as many Snakemake threads, so
          `snakemake -j C` never runs more than C workers.
      blas_threads:
        type: integer
        minimum: 1
        default: 1
        description: >-
          OMP/OpenBLAS/MKL threads of every job (set in the environment unless already
          set), to avoid oversubscription under `snakemake -j`.

  typical_shapes:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Shapes drawn inside the phase diagrams, at the nearest grid point; init omitted
      means the lowest-energy converged state.
    properties:
      rod:
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [v, ell]
          properties:
            v: {type: number, description: reduced volume}
            ell: {type: number, description: rod length}
            init: {enum: [symmetric, asymmetric], description: branch to draw}
      ring:
        type: array
        default: []
        items:
          type: object
          additionalProperties: false
          required: [v, r]
          properties:
            v: {type: number, description: reduced volume}
            r: {type: number, description: ring radius}
            init: {enum: [prolate, oblate], description: branch to draw}

  figures:
    type: object
    additionalProperties: false
    default: {}
    description: Phase-diagram figures (PNG for the report, and PDF).
    properties:
      dpi:
        type: integer
        minimum: 50
        default: 150
        description: Resolution of the PNG figures.
      shape_size:
        type: number
        exclusiveMinimum: 0
        default: 0.09
        description: Size of a drawn typical shape, as a fraction of the axes width.

  rod_figures:
    type: object
    additionalProperties: false
    default: {}
    description: Settings of the rod figures (Figs. 1, 2a, 2c; workflow/rules/rod.smk).
    properties:
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        description: Grid intervals (null or absent - max(N of the rod sweep, 48)).
      tol: {type: number, exclusiveMinimum: 0, description: steady-state tolerance}
      max_wall_per_point: {type: number, exclusiveMinimum: 0, description: seconds per point}
      fig1:
        type: object
        additionalProperties: false
        description: Fig. 1, ell against f at fixed pressure (symmetric shapes).
        properties:
          pressure: {type: number, description: "pressure p = P R0^3/kappa (default -80)"}
          ell: {$ref: "#/$defs/grid", description: rod lengths}
          insets: {type: array, items: {type: number}, description: rod lengths drawn}
      fig2:
        type: object
        additionalProperties: false
        description: Figs. 2a and 2c at one reduced volume, both starts.
        properties:
          v: {type: number, exclusiveMinimum: 0, maximum: 1, description: reduced volume}
          ell: {$ref: "#/$defs/grid", description: rod lengths}
          insets: {type: array, items: {type: number}, description: rod lengths drawn}
  ring_figures:
    type: object
    additionalProperties: false
    default: {}
    description: Settings of the ring figures (Figs. 3a, 3b; workflow/rules/ring.smk).
    properties:
      v: {type: number, exclusiveMinimum: 0, maximum: 1, description: "reduced volume (0.7)"}
      r: {$ref: "#/$defs/grid", description: ring radii}
      extra_r:
        type: array
        items: {type: number}
        description: more radii, e.g. close to the geometric limits
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        description: grid intervals (null - the top-level N)
      insets:
        type: array
        description: shapes drawn above the plots
        items:
          type: object
          additionalProperties: false
          required: [init, r]
          properties:
            init: {enum: [prolate, oblate]}
            r: {type: number}
      energy_ylim:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        description: "[lo, hi] of Fig. 3a (default [1.5, 4.6]: the parts past the folds)"
      force_ylim: {type: array, items: {type: number}, minItems: 2, maxItems: 2}
      dpi: {type: [integer, "null"], minimum: 10, description: PNG resolution}
  impurity:
    type: object
    additionalProperties: false
    default: {}
    description: Settings of the impurity simulations (Sec. 5, Figs. 4-9).
    properties:
      n:
        type: integer
        minimum: 16
        multipleOf: 2
        description: "grid intervals (default 64; the paper: 120)"
      t_end: {type: number, exclusiveMinimum: 0, description: simulated time of every run}
      n_frames: {type: integer, minimum: 2, description: stored frames}
      seed: {type: integer, minimum: 0, description: seed of the random amplitudes}
      l_noise: {type: integer, minimum: 1, description: largest l of the initial noise}
      amplitude:
        type: number
        minimum: 0
        maximum: 0.5
        description: bound of the uniform noise amplitudes
      rtol: {type: number, exclusiveMinimum: 0, description: local error tolerance per step}
      max_wall: {type: number, exclusiveMinimum: 0, description: wall budget of one run (s)}
      snapshots:
        type: ["null", array]
        items: {type: number}
        minItems: 3
        maxItems: 3
        description: three times for the shape figures (null - automatic)
      fig4_n:
        type: integer
        minimum: 0
        description: N of the simulated rates drawn on Fig. 4 (0 - none)
      fig4_l_max: {type: integer, minimum: 2, description: largest l on Fig. 4}
      runs:
        type: object
        description: "parameter sets {figN: {b, a2, a4, lam, d, c0, p}}"
        additionalProperties:
          type: object
          additionalProperties: false
          properties:
            b: {type: number, exclusiveMinimum: 0}
            a2: {type: number}
            a4: {type: number, minimum: 0}
            lam: {type: number}
            d: {type: number, exclusiveMinimum: 0}
            c0: {type: number}
            p: {type: number}
