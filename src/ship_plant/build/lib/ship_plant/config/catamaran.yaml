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
  kinematic_viscosity: 1.1386e-6  # m^2/s, fresh water at 15 C (ITTC 7.5-02-01-03, 2011), ITTC's standard temperature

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
  resistance_fit_speeds: [0.5, 4.0]  # m/s, the surge resistance fit's range (damping): Fn = u / sqrt(g L) = 0.04-0.30
  sway_time_constant: 10.0      # s, T_sway = m22 / Y_v
  yaw_time_constant: 10.0       # s, T_yaw = m66 / N_r
  heave_damping_ratio: 0.3      # zeta_3 (otter.py)
  roll_damping_ratio: 0.2       # zeta_4 (otter.py)
  pitch_damping_ratio: 0.4      # zeta_5 (otter.py)
  drag_coefficient_sway: 1.0    # C_dv, cross-flow drag of a hull side (Hoerner 1965)
  drag_coefficient_heave: 1.0   # C_dw, cross-flow drag of a hull bottom (Hoerner 1965)

hull_form:                 # derived
  displacement: 33.0            # m^3, nabla = mass / rho_water
  demihull_waterplane_area: 24.62   # m^2, A_h = A_wp / 2
  demihull_beam: 1.70972        # m, B_h = A_h / (C_wp L)
  hull_spacing: 4.48028         # m, centreline to centreline, s = B - B_h
  block_coefficient: 0.403120   # -, C_b = nabla / (2 L B_h T)  (paper: 0.64, see above)
  # Resistance (Molland, Turnock & Hudson 2011, Ship Resistance and Propulsion, ch. 10 and 14):
  wetted_surface: 106.208       # m^2, S = 2 (1.7 L T + nabla_h / T), Denny-Mumford per demi-hull (nabla_h = nabla/2)
  slenderness: 7.07041          # -, L / nabla_h^(1/3), demi-hull length-displacement ratio
  form_factor: 1.38569          # -, (1 + beta k) = 3.03 (L / nabla_h^(1/3))^-0.40, catamaran form factor
                                #   regressed on the NPL-based catamaran series (Couser, Molland, Armstrong & Utama
                                #   1997, FAST'97; series of Molland, Wellicome & Couser 1996, Trans. RINA 138;
                                #   C_b 0.397, as here 0.403); the demi-hull alone: 2.76 (.)^-0.40 = 1.26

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

added_mass:                # derived by strip theory with the hull spacing, [A11 ... A66] = -[X_udot ... N_rdot]
  # Sections of each demi-hull, constant over L, reflected in the free surface (the double body):
  #   sway: rigid lid (manoeuvring, low frequency); heave: phi = 0 (high frequency); both give a
  #   2-D body of height 2T and beam B_h.  An ellipse (or plate) moving along one axis has the
  #   added mass rho pi a^2, a the half-axis across the motion (Newman 1977, Marine Hydrodynamics,
  #   sec. 4.13; DNV-RP-C205 Table D-1), half of it below the surface:
  #   a22 = 1/2 rho pi T^2 = 2778.58 kg/m,  a33 = 1/2 rho pi (B_h/2)^2 = 1147.92 kg/m.
  # Hull spacing: the far field of each double-body section is a 2-D dipole of moment
  #   2 pi rho mu = (m_a + rho A) U (Taylor 1928; Newman 1977 sec. 4.13), A = 2 nabla_h / L its area;
  #   at the other hull (distance s) it moves the water by mu / s^2, along the motion for sway
  #   (hulls in line) and against it for heave (hulls side by side).  The interaction per hull:
  #   kappa = (m_a + rho A)^2 / (2 pi rho s^2 m_a), m_a the double body's 2 a22 or 2 a33:
  sway_interaction: 0.0779299   # -, kappa_22 (first order in (T/s)^2; s/T = 3.4)
  heave_interaction: 0.0588837  # -, kappa_33; + when the hulls heave in antiphase (roll), - in phase
  # Clarke, Gedling & Hine 1983 (Trans. RINA 125), per demi-hull (B = B_h), the 3-D and fullness
  #   corrections of the strip values: c22 = 1 + 0.16 C_b B_h/T - 5.1 (B_h/L)^2 = 1.03690,
  #   c66 = 1/12 + 0.017 C_b B_h/T - 0.33 B_h/L = 0.0607980.
  # A11 = 0.1 m                                          (Fossen's Otter, otter.py; strip theory has none)
  # A22 = 2 a22 L c22 (1 + kappa_22)                     = 3.39 m
  # A33 = 2 a33 L (1 - kappa_33)                         = 1.18 m
  # A44 = 2 a33 L (1 + kappa_33) (s/2)^2 + 2 L rho pi T^4 / 16  (the hulls heaving at +-s/2, plus each
  #       section's own roll: a plate of half-width T turning about its centre, rho pi T^4 / 8, halved)
  # A55 = A33 L^2 / 12                                   (heave sections at x, constant over L)
  # A66 = 2 a22 L^3 c66 (1 + kappa_22) + A11 (s/2)^2     (sway sections at x, and surge at +-s/2)
  diagonal: [3300.0, 111803.0, 38891.7, 241707.0, 1050080.0, 2140540.0]

damping:                   # derived; stored as positive magnitudes, the force is -D(nu) nu
  # Surge: the calm-water resistance R(u) = 1/2 rho S (1 + beta k) C_F(u) u^2, C_F = 0.075 / (log10 Re - 2)^2
  #   (ITTC 1957), Re = u L / nu, fitted by d1 u + q1 u^2 over resistance_fit_speeds (36 speeds 0.1 m/s
  #   apart, least squares of the relative error): 204 N (fit 201) at 1 m/s, 1542 N (1551) at 3 m/s,
  #   within 5.6 % everywhere in 0.5-4 m/s.  d1 is no laminar term: it carries C_F's fall with Re
  #   (R grows as u^1.84 over the range), which q1 u^2 alone fits only within 21 %.
  #   Wave resistance is not in the model.  Michell's thin-ship integral (Michell 1898; Newman 1977
  #   ch. 6) for two Wigley demi-hulls of this L, B_h, T at spacing s,
  #   R_W = 4 rho g^2 / (pi U^2) int_0^pi/2 |P + iQ|^2 4 cos^2(k0 sec^2(th) sin(th) s/2) sec^3(th) dth,
  #   P + iQ = int int dy/dx exp(k0 z sec^2 th + i k0 x sec th) dx dz, k0 = g/U^2, estimates it
  #   (an upper estimate: thin-ship theory overestimates it for slender hulls at low Fn):
  #   1.25 N at 1 m/s (0.6 % of R), 89 N at 2 m/s (12 %), 0.51 kN at 3 m/s (33 %), 2.5 kN at 4 m/s
  #   (95 %, Fn 0.30).  The runs here sail at <= 2.3 m/s through the water; a thrust sized for more
  #   than 2 m/s must add it (test_vessel_parameters.py computes these numbers).
  # Linear, kg/s and kg m^2/s (Fossen 2021 ch. 6, as otter.m):
  #   d1 = the fit above, d2 = M22/T_sway, d6 = M66/T_yaw,
  #   d3 = 2 zeta_3 w3 M33, d4 = 2 zeta_4 w4 M44, d5 = 2 zeta_5 w5 M55,
  #   with Mii the diagonal of M_RB + M_A about CO and w_i = sqrt(G_ii / M_ii).
  linear: [42.3294, 14480.3, 111811.0, 392326.0, 3755520.0, 280879.0]
  # Quadratic, kg/m and kg m^2 (paper eqs. 13-14, 1/2 rho C_d A_d; strip theory for rotations):
  #   q1 = the fit above,  q2 = 1/2 rho C_dv (2 L T),  q3 = 1/2 rho C_dw A_wp,
  #   q4 = rho C_dw A_h (s/2)^3 (both hulls heaving at +-s/2 when rolling),
  #   q5 = 2 rho C_dw B_h L^4 / 64,  q6 = 2 rho C_dv T L^4 / 64 (MATH.md, per hull x 2).
  quadratic: [158.243, 23940.0, 24620.0, 276766.0, 5608740.0, 4363060.0]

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
  drag_coefficients: [0.5, 1.0, 1.0]        # C_d: 0.5 surge on a strip's share of the frontal area (unsourced,
                                            #   unchanged; not the calm-water resistance, see damping), 1.0 sway
                                            #   and heave: drag_coefficient_sway, drag_coefficient_heave above
