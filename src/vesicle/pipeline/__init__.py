"""The phase-diagram pipeline (layer 4, docs/architecture.md): the configuration's checks
(:mod:`.config`), the families of problems (:mod:`.families`), the branch job of one
(family, v, c0) with Dask over v (:mod:`.branch_jobs`, entry point :mod:`.sweep`), the grid
pieces read from branch files (:mod:`.grid_pieces`) and the phase datasets
(:mod:`.phase_diagram`), tasks on a dask.distributed cluster (:mod:`.dask_cluster`), and
the phase boundaries as curves over v: located at each v (:mod:`.located_boundaries`) and
traced by two-parameter continuation (:mod:`.traced_boundaries`, with
:mod:`.second_parameter`, :mod:`.curve_tracing`, :mod:`.curve_starts`,
:mod:`.rod_curves`, :mod:`.ring_curves`, :mod:`.curve_checks`,
:mod:`.curves_dataset`)."""
