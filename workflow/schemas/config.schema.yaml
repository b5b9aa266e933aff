$schema: "https://json-schema.org/draft/2020-12/schema"
description: >-
  Configuration of the vesicle workflow (Shibuya, Saito and Hyuga 2000). Units are the
  paper's: lengths in R0 (area 4 pi R0^2), energy in 8 pi kappa, force F R0/(4 pi kappa),
  pressure P R0^3/kappa. Every key has its default here and nowhere else: a key a config
  leaves out takes it (config/README.md); an unknown key is an error.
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
        description: Grid intervals of the branches (null - the N of the family's sweep).
      tol:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1.0e-3
        default: null
        description: >-
          Tolerance of every branch of the family, its sweep's and its figures' included
          (null - the top-level tol).
      max_wall:
        type: number
        exclusiveMinimum: 0
        default: 300.0
        description: >-
          Wall-clock budget of one branch job of the family (every branch of one v), in
          seconds.

  curves:
    type: object
    additionalProperties: false
    description: How the boundaries of one family are traced in v.
    properties:
      v_start:
        type: [number, "null"]
        exclusiveMinimum: 0
        maximum: 1
        default: null
        description: >-
          Reduced volume the curves start from, from the special points of the family's
          branch file there (at the boundaries' N and tol: a branch job is added if the
          boundaries have none at this v); it must lie within the range of the boundaries'
          volumes. Null - 0.7, or the end of that range nearer to it.
      max_wall:
        type: number
        exclusiveMinimum: 0
        default: 120.0
        description: >-
          Wall-clock budget of each traced curve (of each direction of the rod's
          protrusion), in seconds; a curve that exceeds it ends there, and the grid
          volumes past its end are read from their branch files.

  c0_values:
    description: >-
      Spontaneous curvatures C0 R0 (Eq. 1) of a sweep, each in [-50, 50]; one job (one file)
      per (v, c0).
    type: array
    items: {type: number, minimum: -50, maximum: 50}
    minItems: 1
    uniqueItems: true

  c0_curves:
    type: object
    additionalProperties: false
    description: >-
      The boundaries of one family traced in c0 at one v by two-parameter continuation (the
      (c0, ell) or (c0, r) diagram), over the range of the sweep's c0, from c0_start.
    properties:
      enabled:
        type: boolean
        default: false
        description: >-
          Trace them (results/<family>_c0_curves.nc and its figure); needs two c0 or more
          in the family's sweep.
      v:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.7
        description: >-
          The reduced volume of the diagram (a branch job per c0 is added there if the
          sweep has none).
      c0_start:
        type: [number, "null"]
        default: null
        description: >-
          The c0 the curves start from, within the range of the sweep's c0 (null - 0, or
          the end of that range nearer to it).
      max_wall:
        type: number
        exclusiveMinimum: 0
        default: 120.0
        description: Wall-clock budget of each traced curve, in seconds.

  impurity_run:
    type: object
    additionalProperties: false
    description: One parameter set of the impurity dynamics (Sec. 5; docs/impurities.md).
    properties:
      b: {type: number, exclusiveMinimum: 0, description: gradient coefficient}
      a2: {type: number, description: quadratic coefficient}
      a4: {type: number, minimum: 0, description: quartic coefficient}
      lam: {type: number, description: curvature coupling lambda}
      d: {type: number, exclusiveMinimum: 0, description: mobility}
      c0: {type: number, description: spontaneous curvature}
      p: {type: number, description: pressure}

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
      c0:
        $ref: "#/$defs/c0_values"
        default: [0.0]
        description: >-
          Spontaneous curvatures of the rod sweep (and of its located and traced
          boundaries); one job (one file) per (v, c0). [0] - the paper's.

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
        items: {enum: [prolate, oblate, asymmetric]}
        minItems: 1
        uniqueItems: true
        default: [prolate, oblate]
        description: >-
          Initial shapes; each branch is followed up and down in r. asymmetric - also the
          mirror-asymmetric branches switched onto at the antisymmetric branch points of
          the ring jobs of the sweep and of Fig. 3 (the third init of ring_phase.nc,
          Fig. 3c's companion of stable states).
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        default: null
        description: Grid intervals of this sweep (null - the top-level N).
      c0:
        $ref: "#/$defs/c0_values"
        default: [0.0]
        description: >-
          Spontaneous curvatures of the ring sweep (and of its located and traced
          boundaries); one job (one file) per (v, c0). [0] - the paper's.
      model:
        enum: [pinned, area, sliding]
        default: pinned
        description: >-
          The ring's model (vesicle.model.ring_models, docs/ring.md) for every ring job (the
          sweep, the located boundaries, Figs. 3a-b): pinned holds the meridian at
          mid-arclength (the paper's equal-chord scheme with the ring on the middle node),
          area holds it on the parallel halving the area, sliding lets the ring sit where
          the energy prefers.  The symmetric states are the same; the antisymmetric
          stability is the model's.

  boundaries:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Phase boundaries located at each v by continuation on whole branches
      (vesicle.pipeline.located_boundaries), drawn as curves on Figs. 2b and 3c; one job per (family, v).
    properties:
      rod: {$ref: "#/$defs/boundaries", default: {}}
      ring: {$ref: "#/$defs/boundaries", default: {}}

  curves:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Phase boundaries traced in v by two-parameter continuation (vesicle.pipeline.traced_boundaries,
      results/<family>_curves.nc) over the range of the family's boundary volumes, at their
      N and tol, each of those volumes solved exactly and checked against its branch file;
      drawn as curves on Figs. 2b and 3c, the located points as markers. None for a family
      whose boundaries have one v.
    properties:
      rod: {$ref: "#/$defs/curves", default: {}}
      ring: {$ref: "#/$defs/curves", default: {}}

  c0_curves:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Phase boundaries traced in c0 at one v by two-parameter continuation
      (vesicle.pipeline.traced_boundaries with c0 as the second parameter,
      results/<family>_c0_curves.nc), over the range of the family's c0, each of those c0
      solved exactly and checked against its branch file; drawn as the (c0, ell) and
      (c0, r) diagrams (results/figures/rod_c0_ell, ring_c0_r).
    properties:
      rod: {$ref: "#/$defs/c0_curves", default: {}}
      ring: {$ref: "#/$defs/c0_curves", default: {}}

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
      connect_timeout:
        type: number
        exclusiveMinimum: 0
        default: 30
        description: >-
          Seconds a branch job waits for the scheduler of scheduler_address to answer;
          then it fails with one line naming the address (vesicle.pipeline.dask_cluster).
      worker_timeout:
        type: number
        exclusiveMinimum: 0
        default: 300
        description: >-
          Seconds a branch job waits while the scheduler of scheduler_address has no
          worker at all (every worker lost, or none started yet); then it fails naming
          the scheduler and the unfinished tasks. A worker lost while others remain costs
          only the redoing of its tasks.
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
        description: Points {v, ell, init?} of the rod phase diagram (Fig. 2b).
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
        description: Points {v, r, init?} of the ring phase diagram (Fig. 3c).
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
        default: null
        description: Grid intervals (null - the N of the rod sweep).
      fig1:
        type: object
        additionalProperties: false
        default: {}
        description: Fig. 1, ell against f at fixed pressure (symmetric shapes).
        properties:
          pressure:
            type: number
            default: -80.0
            description: Pressure p = P R0^3/kappa.
          ell:
            $ref: "#/$defs/grid"
            default: {start: 2.0, stop: 5.0, step: 0.1}
            description: Rod lengths.
          insets:
            type: array
            items: {type: number}
            default: [2.4, 3.2, 4.0, 4.8]
            description: Rod lengths whose shapes are drawn above the plot.
      fig2:
        type: object
        additionalProperties: false
        default: {}
        description: Figs. 2a and 2c at one reduced volume, both starts.
        properties:
          v:
            type: number
            exclusiveMinimum: 0
            maximum: 1
            default: 0.7
            description: Reduced volume.
          ell:
            $ref: "#/$defs/grid"
            default: {start: 3.6, stop: 7.0, step: 0.1}
            description: Rod lengths.
          insets:
            type: array
            items: {type: number}
            default: [4.2, 5.0, 6.0, 7.0]
            description: Rod lengths whose shapes are drawn above the plots.

  ring_figures:
    type: object
    additionalProperties: false
    default: {}
    description: Settings of the ring figures (Figs. 3a, 3b; workflow/rules/ring.smk).
    properties:
      v:
        type: number
        exclusiveMinimum: 0
        maximum: 1
        default: 0.7
        description: Reduced volume (the paper's 0.7).
      r:
        $ref: "#/$defs/grid"
        default: {start: 0.02, stop: 1.30, step: 0.02}
        description: Ring radii, in R0.
      extra_r:
        type: array
        items: {type: number}
        default: [1.305, 1.31, 1.315, 1.318]
        description: >-
          More radii, e.g. close to the geometric limits; radii outside
          [r_min(v), r_max(v)] are recorded as infeasible.
      N:
        type: [integer, "null"]
        minimum: 16
        multipleOf: 2
        default: null
        description: Grid intervals (null - the top-level N).
      insets:
        type: array
        description: Shapes drawn above the plots.
        default:
          - {init: prolate, r: 0.05}
          - {init: prolate, r: 0.42}
          - {init: prolate, r: 0.9}
          - {init: prolate, r: 1.16}
          - {init: oblate, r: 0.7}
          - {init: oblate, r: 1.22}
          - {init: oblate, r: 1.3}
        items:
          type: object
          additionalProperties: false
          required: [init, r]
          properties:
            init: {enum: [prolate, oblate], description: branch}
            r: {type: number, description: ring radius}
      energy_ylim:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [1.5, 4.6]
        description: >-
          [lo, hi] of Fig. 3a (the parts past the folds; E diverges at the limits).
      force_ylim:
        type: array
        items: {type: number}
        minItems: 2
        maxItems: 2
        default: [-10.0, 12.0]
        description: "[lo, hi] of Fig. 3b (f diverges at the limits)."
      dpi:
        type: [integer, "null"]
        minimum: 10
        default: null
        description: PNG resolution (null - figures.dpi).

  impurity:
    type: object
    additionalProperties: false
    default: {}
    description: >-
      Settings of the impurity simulations (Sec. 5, Figs. 4-9; workflow/rules/impurity.smk;
      the paper's setting in docs/impurities.md).
    properties:
      n:
        type: integer
        minimum: 16
        multipleOf: 2
        default: 64
        description: Grid intervals of every run (the paper used 120).
      t_end:
        type: number
        exclusiveMinimum: 0
        default: 1.0
        description: Simulated time of every run, in eta R0^4/kappa.
      n_frames:
        type: integer
        minimum: 2
        default: 121
        description: Stored frames, t = 0 and geometric in [1e-3 t_end, t_end].
      seed:
        type: integer
        minimum: 0
        default: 0
        description: Seed of the random Legendre amplitudes of phi.
      l_noise:
        type: integer
        minimum: 1
        default: 32
        description: Largest l of the initial noise.
      amplitude:
        type: number
        minimum: 0
        maximum: 0.5
        default: 1.0e-3
        description: Bound of the uniform noise amplitudes.
      rtol:
        type: number
        exclusiveMinimum: 0
        default: 1.0e-3
        description: Local error tolerance of the adaptive integrator, per step.
      max_wall:
        type: number
        exclusiveMinimum: 0
        default: 3600.0
        description: Wall-clock budget of one run, in seconds.
      snapshots:
        type: ["null", array]
        items: {type: number}
        minItems: 3
        maxItems: 3
        default: null
        description: >-
          Three times for the shape figures (null - the early stage, the geometric mean of
          early and end, and t_end).
      fig4_n:
        type: integer
        minimum: 0
        default: 32
        description: N of the simulated growth rates drawn on Fig. 4 (0 - none).
      fig4_l_max:
        type: integer
        minimum: 2
        default: 10
        description: Largest l drawn on Fig. 4.
      runs:
        type: object
        default: {}
        description: >-
          The parameter sets of the runs, one job and one figure each: Figs. 5-9 (a key
          left out keeps the figure's value), and any other name (a key left out takes the
          value of Fig. 6).
        properties:
          fig5:
            description: "Fig. 5: a2 = -1."
            default: {}
            allOf: [{$ref: "#/$defs/impurity_run"}]
            properties:
              b: {default: 0.1}
              a2: {default: -1.0}
              a4: {default: 1.0}
              lam: {default: 3.0}
              d: {default: 1.0}
              c0: {default: 0.0}
              p: {default: 0.0}
          fig6:
            description: "Fig. 6: a2 = 1, lambda = 3."
            default: {}
            allOf: [{$ref: "#/$defs/impurity_run"}]
            properties:
              b: {default: 0.1}
              a2: {default: 1.0}
              a4: {default: 1.0}
              lam: {default: 3.0}
              d: {default: 1.0}
              c0: {default: 0.0}
              p: {default: 0.0}
          fig7:
            description: "Fig. 7: as Fig. 6 with lambda = 2.5."
            default: {}
            allOf: [{$ref: "#/$defs/impurity_run"}]
            properties:
              b: {default: 0.1}
              a2: {default: 1.0}
              a4: {default: 1.0}
              lam: {default: 2.5}
              d: {default: 1.0}
              c0: {default: 0.0}
              p: {default: 0.0}
          fig8:
            description: "Fig. 8: as Fig. 6 with b = 0.05."
            default: {}
            allOf: [{$ref: "#/$defs/impurity_run"}]
            properties:
              b: {default: 0.05}
              a2: {default: 1.0}
              a4: {default: 1.0}
              lam: {default: 3.0}
              d: {default: 1.0}
              c0: {default: 0.0}
              p: {default: 0.0}
          fig9:
            description: "Fig. 9: as Fig. 6 under the pressure p = -40."
            default: {}
            allOf: [{$ref: "#/$defs/impurity_run"}]
            properties:
              b: {default: 0.1}
              a2: {default: 1.0}
              a4: {default: 1.0}
              lam: {default: 3.0}
              d: {default: 1.0}
              c0: {default: 0.0}
              p: {default: -40.0}
        additionalProperties:
          allOf: [{$ref: "#/$defs/impurity_run"}]
          properties:
            b: {default: 0.1}
            a2: {default: 1.0}
            a4: {default: 1.0}
            lam: {default: 3.0}
            d: {default: 1.0}
            c0: {default: 0.0}
            p: {default: 0.0}
