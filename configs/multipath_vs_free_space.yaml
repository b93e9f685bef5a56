# Sea multipath against free-space point scatterers: the same ship, sea and seed, traced by Sionna RT with the sea
# reflecting (four paths per scattering point) -- compare with configs/paper_sea_state_4.yaml (free space), or
# run with `backend: image_method` for the analytic flat-sea model. 2 s keep the ray-traced run short.
name: multipath_vs_free_space
description: LCU 1610, sea state 4, Sionna RT with sea reflection (compare with free space)
seed: 1
duration_s: 2.0
backend: sionna
sea:
  sea_state: 4
  heading_deg: 45
  reflect: true
  temperature_c: 20
  salinity_psu: 35
ship:
  speed_kn: 5
geometry:
  range_m: 5000
  course_deg: 45
processing:
  spectrogram_length: 64
  spectrogram_hop: 8
cases:
  - {name: all, dofs: [heave, roll, pitch, yaw]}
