"""The membrane model of Sec. 2 (layer 1, docs/architecture.md): the units
(:mod:`.units`), the finite-difference operators on a meridian (:mod:`.operators`), the
geometry of a contour with its curvatures, area, volume and bending energy (Eqs. 1, 8, 9;
:mod:`.geometry`), where the nodes sit (:mod:`.gauge`), how a ring holds the membrane
(:mod:`.ring_models`), the dissipative dynamics and the problem it is solved for
(Eqs. 4-6, 10, 11; :mod:`.dynamics`), initial shapes (:mod:`.shapes`), the geometric limits
of Secs. 3 and 4 (:mod:`.limits`), and the conventions of the result files
(:mod:`.variables`, :mod:`.datasets`)."""
