"""From one solve to a whole run, in the order a newcomer meets them:

* one solve — :mod:`.solve` (the request, the pipeline, the contact's active set, the result),
  its two discretisations :mod:`.discretisation` (triangulated surface, meridian), the linear
  solvers :mod:`.linear`, the contact with a confinement :mod:`.contact` and the
  ``[confinement]`` section :mod:`.confinement`;
* the kinds of cell — :mod:`.cells` (everything that differs between a triangulated cell and
  an axisymmetric one);
* one time step — :mod:`.state` (what a step starts from), :mod:`.stepper` (``state -> next
  state``), :mod:`.schemes` (Euler, step doubling and extrapolation, BDF2),
  :mod:`.time_settings` (the ``[time]`` section), :mod:`.thickness`, :mod:`.volume`,
  :mod:`.regulator_update`, :mod:`.record` (the time-series row) and :mod:`.stop_rules`;
* between steps — :mod:`.remeshing`; the loop — :mod:`.time_loop`.
"""
