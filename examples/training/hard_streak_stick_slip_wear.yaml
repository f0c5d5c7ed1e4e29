# A training scenario of `drilltwin train`: the well of `drilltwin demo` (examples/demo_well.yaml,
# the 8.5-in section of Volve 15/9-F-9 A; see that file for where each number comes from) with a
# training: section of scripted events and the score's settings (drilltwin.twin.training).
# Events: a harder streak in the first layer from 1003 m, stick-slip onset (bit-rock friction up,
# torsional damping down) at 2 min, and the bit's wear flat growing from 1.0 to 1.3 mm over
# 4 min from 5 min.
name: "Training: hard streak, stick-slip onset and bit wear (Volve 15/9-F-9 A, 8.5-in)"

well:
  depth: 1206 m                  # data: the section's deepest row, 1205.8 m MD
  hole_size: 8.5 in              # data: Diameter mm 215.9
  mud:
    density: 1.1983 g/cm3       # data: median Mud Density In of the rotary rows
    plastic_viscosity: 20 cP     # assumed: the log has no rheology (as thesis_8.5in.yaml)
    yield_point: 15 lbf/100ft2   # assumed: as thesis_8.5in.yaml
  survey:                        # data: MD / Hole Depth (TVD) of the whole log, a station every
    # >= 10 m where TVD was updated (ΔTVD <= ΔMD, dogleg <= 10°/30 m), vertical tie-in at
    # surface, continued along the last tangent (58.8°) to 30 m below TD
    md: [0.00, 491.03, 515.11, 525.17, 535.23, 545.29, 555.35, 565.40, 575.46, 585.52, 595.58, 605.64, 615.70, 625.75, 635.81, 645.87, 655.93, 665.99, 676.05, 686.10, 696.16, 706.26, 716.28, 726.34, 736.40, 746.46, 756.51, 766.57, 776.63, 786.69, 796.75, 806.81, 816.86, 826.92, 836.98, 847.04, 899.16, 917.75, 956.16, 966.98, 977.04, 987.10, 997.15, 1007.21, 1017.27, 1027.33, 1037.39, 1047.44, 1057.50, 1067.56, 1077.62, 1087.68, 1097.74, 1107.80, 1117.85, 1127.91, 1137.97, 1148.03, 1158.09, 1168.15, 1178.20, 1188.26, 1198.32, 1236.00]
    tvd: [0.00, 490.76, 514.48, 524.32, 534.12, 543.87, 553.57, 563.21, 572.78, 582.28, 591.71, 601.07, 610.38, 619.63, 628.83, 637.98, 647.08, 656.12, 665.10, 674.00, 682.81, 691.57, 700.30, 708.99, 717.63, 726.21, 734.72, 743.15, 751.48, 759.70, 767.82, 775.83, 783.73, 791.55, 799.26, 806.88, 843.93, 856.29, 880.36, 886.77, 892.62, 898.39, 904.08, 909.70, 915.23, 920.70, 926.08, 931.38, 936.61, 941.78, 946.95, 952.13, 957.30, 962.48, 967.66, 972.85, 978.03, 983.22, 988.42, 993.61, 998.82, 1004.02, 1009.23, 1028.73]
    friction_factor: 0.2         # assumed: string-hole friction factor of the Johancsik
    # soft-string model (a depth log has no off-bottom rotating torque to fit it to); it takes
    # 4.3-4.6 kN*m of the layers' median surface torque off
    # as string friction

rig:                             # data: quantiles of the section's rotary rows
  max_hook_load: 350 t           # assumed: not in the log (the hook load there includes the block)
  max_wob: 118.1 kN           # data: p75 WOB (12.04 t): the auto-
  # driller drives to its WOB limit; the log's driller held a median 11.34 t (p95 13.71 t)
  max_rotary_speed: 194.7 rpm     # data: p95 rotary speed
  max_torque: 10.93 kN*m          # data: p95 surface torque + 10 %

bit:
  diameter: 8.5 in               # data: Diameter mm 215.9
  blades: 6                      # assumed: as thesis_8.5in.yaml
  wear_flat: 0.001 m               # assumed: as thesis_8.5in.yaml (sigma below carries the contact)
  xi: 0.7                        # assumed: zeta = tan(theta + psi), 15° back rake + 20° interface
  # friction angle (Detournay & Defourny 1992)
  gamma: 1.3                     # assumed: as thesis_8.5in.yaml
  mu: 0.274                     # data: mu*gamma = 0.356 from the layers' torque balance

drill_string:                    # the thesis string (6.5-in collars + 5-in pipe fit 8.5-in hole)
  sections:
    - item: DC 6-1/2 x 2-13/16 NC50
      length: 250 m
    - item: DP 5 19.5 S-135
      length: 750 m             # to surface with the bit at the start depth
  youngs_modulus: 209 GPa
  shear_modulus: 79.3 GPa
  damping_ratio: 0.05
  lumping: bha+third-pipe

simulation:
  wob: 113.5 kN                    # data: median WOB of layer 1
  rotary_speed: 193.5 rpm            # data: median rotary speed of layer 1
  duration: 30 s
  time_step: 1.0e-3 s
  start_depth: 1000 m             # data: where the section's steady drilling starts
  perturbation: 0.0

formation:
  # Layers: splits of gamma ray and log drilling strength (drilltwin.plan.well_from_log). The
  # log has no formation tops, so the layers are numbered, not named. Rock per layer from the
  # E-S diagram of the bit loads (surface torque minus the soft-string friction): epsilon = the
  # 5 % quantile of E (the bound epsilon <= E); sigma from the axial balance at the layer's
  # median WOB, speed and ROP (thesis Eq. 3-23), so the model drills at the median ROP there.
  layers:
    - name: layer 1, GR 25 gAPI
      top: 1000.0 m
      base: 1114.9 m
      # data: 745 rows; medians WOB 113.5 kN, 193 rpm, ROP 47.7 m/h,
      # surface torque 8.54 kN*m, bit torque 4.29 kN*m; model ROP there 47.7 m/h;
      # friction line E0 58 MPa [42, 88], mu*gamma 0.48 [0.37, 0.54]
      epsilon: 129.7 MPa
      sigma: 676.2 MPa
      ucs: 20 MPa                # assumed: the log has no strength; the twin does not use it
    - name: layer 2, GR 31 gAPI
      top: 1114.9 m
      base: 1145.4 m
      # data: 200 rows; medians WOB 110.0 kN, 193 rpm, ROP 46.5 m/h,
      # surface torque 9.06 kN*m, bit torque 4.60 kN*m; model ROP there 46.5 m/h;
      # friction line E0 55 MPa [31, 78], mu*gamma 0.57 [0.48, 0.66]
      epsilon: 126.6 MPa
      sigma: 661.9 MPa
      ucs: 20 MPa                # assumed: the log has no strength; the twin does not use it
    - name: layer 3, GR 25 gAPI
      top: 1145.4 m
      base: 1206.0 m
      # data: 392 rows; medians WOB 115.7 kN, 194 rpm, ROP 40.6 m/h,
      # surface torque 9.53 kN*m, bit torque 4.97 kN*m; model ROP there 40.6 m/h;
      # friction line E0 -31 MPa [-61, 50], mu*gamma 0.87 [0.61, 0.96]
      epsilon: 185.2 MPa
      sigma: 619.2 MPa
      ucs: 20 MPa                # assumed: the log has no strength; the twin does not use it

training:
  target_depth: 1007 m
  time_limit: 12 min             # rig time; 240 s of wall time at the NMPC's 3x
  par_time: 10 min
  events:
    - type: formation
      depth: 1003 m
      layer: 0                   # the first layer's rock from here on (the twin is not told)
      epsilon: 190 MPa
      sigma: 700 MPa
    - type: stick_slip
      at: 2 min
      mu: 0.45                   # from 0.274
      damping_factor: 0.2
    - type: bit_wear
      at: 5 min
      wear_flat: 1.3 mm          # from 1.0 mm: the bit's contact force rises to 95 kN
      over: 4 min
