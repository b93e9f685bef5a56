# Default scenario: the paper's landing craft (LCU 1610) in sea state 4, free-space point scatterers,
# the paper's radar (3 GHz, 100 MHz LFM, PRF 500 Hz). Runs in a few seconds.
name: default
description: LCU 1610 in sea state 4, bow seas from starboard, 5 s, free-space point scatterers
seed: 1
duration_s: 5.0
backend: free_space
sea:
  sea_state: 4
  spectrum: ittc
  heading_deg: 45
ship:
  speed_kn: 5
geometry:
  range_m: 5000
  course_deg: 45
cases:
  - {name: all, dofs: [heave, roll, pitch, yaw]}
  - {name: pitch, dofs: [pitch]}
  - {name: roll, dofs: [roll]}
