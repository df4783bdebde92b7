# The catamaran of Aumtab & Wanichanon 2022 (J. Mar. Sci. Eng. 10, 153), Table 1,
# completed for a 6-DOF Fossen model.  Units are SI throughout.
#
# Frames (Fossen): body origin CO on the centreline, midships, at the still
# waterline; axes forward-starboard-down (FRD).  World frame NED, z = 0 at the
# equilibrium draught (the paper's z(0) = -1.33 m is the height of its reference
# point, not a heave offset).
#
# Every value the paper does not give is derived here with its formula and
# source; test_vessel_parameters.py recomputes each derived value from the ones
# above it, so editing an input without its consequences fails the tests.
#
# Inconsistencies in Table 1, and how they are resolved:
# * rho * volume = 1000 * 35.054 = 35.05 t, but the weight is 33 t.  We keep the
#   weight (it sets M) and derive the displaced volume from it: 33.0 m^3.
# * C_b = 0.64 with A_wp = 49.24 m^2 needs a demi-hull waterplane coefficient of
#   1.27 (> 1, impossible).  We keep A_wp (it sets heave stiffness) and an
#   assumed C_wp = 0.80, which gives the demi-hull beam and C_b = 0.403.

environment:
  rho_water: 1000.0        # kg/m^3, fresh water (the paper's river)
  gravity: 9.81            # m/s^2

main_particulars:          # paper, Table 1
  length: 18.0             # m, length of hull L
  beam_overall: 6.19       # m, beam of hull B (outer edge to outer edge)
  depth: 3.24              # m, maximum depth D
  draught: 1.33            # m, maximum draught T
  mass: 33000.0            # kg, weight
  waterplane_area: 49.24   # m^2, both demi-hulls

assumptions:               # not in the paper; each a stated choice
  waterplane_coefficient: 0.80  # demi-hull C_wp, typical slender hull (Lewis 1988, PNA vol. I)
  kg_over_depth: 0.5            # KG / D, centre of gravity at half depth
  roll_gyration_over_beam: 0.37 # R44 / B, Fossen's Otter uses 0.35-0.40 (otter.py)
  pitch_gyration_over_length: 0.25  # R55 / L (otter.py)
  yaw_gyration_over_length: 0.25    # R66 / L (otter.py)
  surge_time_constant: 20.0     # s, T_surge = m11 / X_u (time-constant form, Fossen 2021 ch. 6)
  sway_time_constant: 10.0      # s, T_sway = m22 / Y_v
  yaw_time_constant: 10.0       # s, T_yaw = m66 / N_r
  heave_damping_ratio: 0.3      # zeta_3 (otter.py)
  roll_damping_ratio: 0.2       # zeta_4 (otter.py)
  pitch_damping_ratio: 0.4      # zeta_5 (otter.py)
  drag_coefficient_surge: 0.5   # C_du on the frontal area of both hulls
  drag_coefficient_sway: 1.0    # C_dv, cross-flow drag of a hull side (Hoerner 1965)
  drag_coefficient_heave: 1.0   # C_dw, cross-flow drag of a hull bottom (Hoerner 1965)

hull_form:                 # derived
  displacement: 33.0            # m^3, nabla = mass / rho_water
  demihull_waterplane_area: 24.62   # m^2, A_h = A_wp / 2
  demihull_beam: 1.70972        # m, B_h = A_h / (C_wp L)
  hull_spacing: 4.48028         # m, centreline to centreline, s = B - B_h
  block_coefficient: 0.403120   # -, C_b = nabla / (2 L B_h T)  (paper: 0.64, see above)

hydrostatics:              # derived (Fossen 2021 sec. 4.2; MATH.md)
  kb: 0.884938             # m, KB = (5T/2 - nabla/A_wp) / 3 (Morrish's formula)
  waterplane_inertia_transverse: 259.092  # m^4, I_T = 2 (A_h B_h^2/12 + A_h (s/2)^2), rectangles of equal area
  waterplane_inertia_longitudinal: 1329.48  # m^4, I_L = 2 A_h L^2 / 12
  bm_transverse: 7.85127   # m, BM_T = I_T / nabla
  bm_longitudinal: 40.2873 # m, BM_L = I_L / nabla
  kg: 1.62                 # m, KG = kg_over_depth * D
  gm_transverse: 7.11621   # m, GM_T = KB + BM_T - KG
  gm_longitudinal: 39.5522 # m, GM_L = KB + BM_L - KG

rigid_body:                # derived
  center_of_gravity: [0.0, 0.0, -0.29]  # m, r_g in FRD, z_g = T - KG (above the waterline)
  inertia_cg: [173101.0, 668250.0, 668250.0]  # kg m^2, I_g = m R^2: R44 = 0.37 B, R55 = R66 = 0.25 L

added_mass:                # derived, ratios of Fossen's Otter (otter.py, otter.m)
  # [A11, A22, A33, A44, A55, A66] = -[X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot]
  #   = [0.1 m, 1.5 m, 1.0 m, 0.2 I_x, 0.8 I_y, 1.7 I_z]   (kg, kg m^2)
  diagonal: [3300.0, 49500.0, 33000.0, 34620.1, 534600.0, 1136020.0]

damping:                   # derived; stored as positive magnitudes, the force is -D(nu) nu
  # Linear, kg/s and kg m^2/s (Fossen 2021 ch. 6, as otter.m):
  #   d1 = M11/T_surge, d2 = M22/T_sway, d6 = M66/T_yaw,
  #   d3 = 2 zeta_3 w3 M33, d4 = 2 zeta_4 w4 M44, d5 = 2 zeta_5 w5 M55,
  #   with Mii the diagonal of M_RB + M_A about CO and w_i = sqrt(G_ii / M_ii).
  linear: [1815.0, 8250.0, 107131.0, 278547.0, 3143210.0, 180428.0]
  # Quadratic, kg/m and kg m^2 (paper eqs. 13-14, 1/2 rho C_d A_d; strip theory for rotations):
  #   q1 = 1/2 rho C_du (2 B_h T),  q2 = 1/2 rho C_dv (2 L T),  q3 = 1/2 rho C_dw A_wp,
  #   q4 = rho C_dw A_h (s/2)^3 (both hulls heaving at +-s/2 when rolling),
  #   q5 = 2 rho C_dw B_h L^4 / 64,  q6 = 2 rho C_dv T L^4 / 64 (MATH.md, per hull x 2).
  quadratic: [1136.97, 23940.0, 24620.0, 276766.0, 5608740.0, 4363060.0]

windage:                   # above-water geometry for wind loads (Blendermann 1994; Fossen 2021 sec. 10.1)
  superstructure_length: 8.0    # m, assumed deckhouse l_s (not in the paper)
  superstructure_breadth: 5.0   # m, assumed b_s
  superstructure_height: 2.5    # m, assumed h_s
  frontal_area: 24.3229    # m^2, A_F = B (D - T) + b_s h_s
  lateral_area: 54.38      # m^2, A_L = L (D - T) + l_s h_s
  centroid_height: 1.76596 # m, s_H above the waterline: area-weighted centroids of hull side and deckhouse
  centroid_longitudinal: 0.0  # m, s_L ahead of midships: deckhouse assumed centred
  # Blendermann's [CD_t, CD_lAF(0), CD_lAF(pi), delta, kappa] for a ferry (Fossen 2021 Table 10.2,
  # MSS blendermann94.m, vessel 8): a river catamaran with a deckhouse.
  blendermann_coefficients: [0.90, 0.45, 0.50, 0.80, 1.1]

morison:                   # strips of both demi-hulls for wave loads (paper eq. 19)
  strips_per_hull: 12      # -, strips of length L / 12 = 1.5 m, at T/2 below the waterline
  # Per body axis [x, y, z] of a rectangular section B_h x T (B_h/T = 1.29):
  added_mass_coefficients: [0.1, 1.0, 1.0]  # C_a: 0.1 surge (as A11 = 0.1 m), 1.0 for a rectangle (DNV-RP-C205 Table D-1)
  drag_coefficients: [0.5, 1.0, 1.0]        # C_d: the calm-water drag coefficients above
