"""The Mitsuba / Dr.Jit runtime that the ray-cast backends (``po``, ``sionna``) run on.

* :mod:`shipsim.rt.llvm` -- finds a libLLVM that Dr.Jit's LLVM backend can use and selects the Mitsuba variant
  ``llvm_ad_mono_polarized`` (:func:`shipsim.rt.llvm.init_mitsuba`, optionally importing Sionna RT too);
* :mod:`shipsim.rt.mesh` -- Mitsuba meshes, ray-cast scenes and ray tests from numpy arrays;
* :mod:`shipsim.rt.scenefile` -- writes the Mitsuba XML scene (``shipsim scene``) and resolves a run's scene and
  hull mesh files.

Importing this subpackage or any of its modules imports neither Mitsuba nor Dr.Jit nor Sionna: only calling
:func:`~shipsim.rt.llvm.init_mitsuba` (directly or through :mod:`shipsim.rt.mesh`) does. It imports nothing from
:mod:`shipsim.backends`; the Sionna backend itself is :mod:`shipsim.backends.sionna`.
"""
