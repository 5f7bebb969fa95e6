"""The two discretisations of one solve: the triangulated P2 surface (:mod:`.triangulated`,
its dof layout and rigid-mode constraints in :mod:`.triangulated_constraints`) and the P2
meridian of a surface of revolution (:mod:`.meridian`). Each is a
:class:`~activeshell.solver.solve.system.Discretiser` of the shared pipeline."""
