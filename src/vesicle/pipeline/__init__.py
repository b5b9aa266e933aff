"""The phase-diagram pipeline (layer 4, docs/architecture.md): the configuration and its
checks (:mod:`.config`), the families of problems (:mod:`.families`), the branch jobs and
grids of a sweep (:mod:`.sweep`), tasks on a dask.distributed cluster
(:mod:`.dask_cluster`), and the phase boundaries as curves over v: located at each v
(:mod:`.located_boundaries`) and traced by two-parameter continuation
(:mod:`.traced_boundaries`)."""
