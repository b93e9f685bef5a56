# The paper's sea-state-4 scenario (configs/paper_sea_state_4.yaml) seen against its own sea: NRL sea clutter
# (Gregers-Hansen & Mital 2012) with compound-K statistics and a Doppler spectrum carried by the run's waves (a
# rough-sea factor, sea.roughness, applies only to the multipath backends with sea.reflect: true; none here).
# At the paper's geometry (radar 20 m up, ship at 5 km: grazing 0.23 deg) the clutter is weak (SCR ~ 42 dB for the
# strongest point); docs/results.md ("Sea clutter") shows it against a higher radar as well.
name: paper_sea_state_4_clutter
description: LCU 1610 in sea state 4 against NRL sea clutter of the same sea (paper Fig. 6 geometry)
seed: 1
duration_s: 10.0
backend: free_space
sea:
  sea_state: 4
  spectrum: ittc
  heading_deg: 45
  clutter: nrl
ship:
  speed_kn: 5
  scatterers: lcu1610
motion:
  num_frequencies: 200
geometry:
  range_m: 5000
  course_deg: 45
radar:
  carrier_hz: 3.0e9
  bandwidth_hz: 100.0e6
  prf_hz: 500
  pulse_width_s: 10.0e-6
  azimuth_beamwidth_deg: 2.0
  elevation_beamwidth_deg: 10.0
processing:
  motion_compensation: true
  spectrogram_length: 128
  spectrogram_hop: 8
cases:
  - {name: all, dofs: [heave, roll, pitch, yaw]}
  - {name: pitch, dofs: [pitch]}
  - {name: roll, dofs: [roll]}
