"""ISAR imaging of the ship in its seaway, with the truth to check every image against.

The ship's rotation relative to the line of sight (roll, pitch, yaw in a seaway) spreads its scatterers in Doppler;
a range-Doppler image of an imaging window is the ISAR image. Every function here is pure numpy/scipy, takes plain
arrays and parameters in SI (docstrings give units in brackets and shapes), and raises a plain ``ValueError``
naming its own parameter.

* :mod:`~shipsim.isar.truth` -- per window, from the motion and the scatterer positions: the effective rotation
  vector Omega_eff, the image-plane normal, the cross-range axis, the Doppler scale, each scatterer's predicted
  (range, cross-range, Doppler) at the window centre and the view type;
* :mod:`~shipsim.isar.formation` -- range-Doppler (windowed FFT over slow time) and range-instantaneous-Doppler
  (STFT per range bin; smoothed pseudo Wigner-Ville) images;
* :mod:`~shipsim.isar.compensation` -- translational motion compensation without the truth: range alignment
  (envelope correlation; minimum entropy of the mean profile) and phase autofocus (dominant scatterer, phase
  gradient autofocus, minimum entropy), and the truth-based ideal compensation;
* :mod:`~shipsim.isar.selection` -- imaging-time selection: maximum contrast over position and length
  (Martorella and Berizzi 2005), a rule from the motion, a fixed window;
* :mod:`~shipsim.isar.scaling` -- cross-range scaling from the data (chirp rates against range);
* :mod:`~shipsim.isar.metrics` -- image contrast, Shannon and Renyi entropy, PSLR and ISLR;
* :mod:`~shipsim.isar.extent` -- the ship's range extent from an image's range profile, corrected for the point
  response's width, and its length from the extent;
* :mod:`~shipsim.isar.plots` -- figures (matplotlib, imported inside the functions).

Signs follow docs/conventions.md: Doppler f_D = -(2/lambda) dR/dt is positive for a closing scatterer, so a
slow-time FFT bin at f [Hz] is a scatterer at cross-range x = f lambda / (2 |Omega_eff|) along
c = Omega_eff x u / |Omega_eff| (u the line of sight from the radar to the ship).
"""
