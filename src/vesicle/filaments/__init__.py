"""Vesicles held by a filament (layer 3, docs/architecture.md): the steady problem as a
continuation system (:mod:`.system`), the rigid rod of Sec. 3 (:mod:`.rod`), the ring of
Sec. 4 (:mod:`.ring`), the branch file of one v (:mod:`.branch_file`), the special points
read from it (:mod:`.special_points`) and the phase boundaries of one v
(:mod:`.phase_boundaries`)."""
