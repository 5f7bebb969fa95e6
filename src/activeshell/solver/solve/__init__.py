"""One solve of a step, written once for every kind of surface.

eq:discr-Lagrangian / eq:Lagrangian-volume-change: the discrete force balance of the chosen
formulation (the Rayleighian's stationarity or the virtual-power statement, see
:mod:`activeshell.model.operator`) plus one scalar constraint ``∫ U·n dA = V̇`` with the pressure
``P`` as multiplier (``P > 0``: the inside pushes outward)::

    K x - P g = -f,    gᵀ x = V̇

solved with one factorisation of ``K`` and two right-hand sides (Schur complement on ``P``).

:mod:`.request` is what a solve is asked (:class:`~.request.SolveRequest`), :mod:`.result` what
it returns (:class:`~.result.StepResult`). :func:`.pipeline.solve_request` is discretise ->
assemble (:mod:`.assembly`) -> constrain and solve (:mod:`.pressure`, repeated on the contact's
active set by :mod:`.active_set`) -> diagnose (:mod:`.diagnostics`). What a kind of surface must
give the pipeline is the :class:`~.system.Discretiser` protocol; the two kinds are in
:mod:`activeshell.solver.discretisation`.
"""
