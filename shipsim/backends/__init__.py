"""Propagation backends: each turns scatterer states on every pulse into a :class:`shipsim.paths.PathTable`.

* ``free_space``   -- direct radar-scatterer-radar paths (the paper's point-scatterer model)
* ``image_method`` -- analytic flat-sea multipath (four paths per point), Fresnel reflection of sea water
* ``sionna``       -- Sionna RT ray tracing of a Mitsuba scene (:mod:`shipsim.backends.sionna`, on the Mitsuba
  runtime of :mod:`shipsim.rt`; Sionna is imported only when the backend is built)
* ``po``           -- physical optics of the hull mesh, shadowing by Mitsuba ray casts (:mod:`shipsim.backends.po`)
"""
