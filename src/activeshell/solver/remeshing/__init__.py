"""Remeshing, in one place: when and how a run remeshes (:mod:`.policy`, a transform of the
state between two steps), what it asks of the kind of cell (:mod:`.request`), the sizes
(:mod:`.sizes`), and the two remeshers: MMG on a triangulated surface (:mod:`.surface`) and the
redistribution of a meridian's nodes (:mod:`.meridian`)."""
