# The actuator set of the paper's 18 m, 33 t catamaran (Aumtab & Wanichanon 2022): a
# fixed-pitch propeller with a rudder behind it on each demi-hull, a bow tunnel thruster
# and two active roll fins.  The paper has no actuators; each number below is sized from
# the hull of catamaran.yaml with its formula and source, or marked as an assumption.
# Units SI; positions in body FRD about CO (midships, centreline, still waterline, z down).
#
# Hull numbers used (catamaran.yaml): L = 18 m, T = 1.33 m, demi-hull beam B_h = 1.70972 m,
# hull spacing s = 4.48028 m (demi-hull centrelines at y = +-s/2 = +-2.24014 m), lateral
# windage A_L = 54.38 m^2, stern at x = -L/2 = -9 m.
#
# Propulsion power, for a design speed at the resistance hump, Fn = 0.5
# (U = 0.5 sqrt(g L) = 6.644 m/s, 12.9 kn; displacement catamarans are driven below it,
# Insel & Molland 1992, "An investigation into the resistance components of high speed
# displacement catamarans", Trans. RINA 134).  catamaran.yaml's resistance there:
#   R_F = d1 U + q1 U^2 = 42.3294 * 6.644 + 158.243 * 6.644^2 = 7.27 kN (its ITTC-57 fit,
#   extrapolated from 4 m/s) plus its Michell wave-resistance estimate R_W = 16.39 kN
#   (test_vessel_parameters._michell_wave_resistance at 6.644 m/s): R = 23.65 kN,
#   P_E = R U = 157 kW; eta_D = 0.55 (twin open FPP, assumed) and a 15 % sea margin:
#   P_D = 157 / 0.55 * 1.15 = 329 kW: 2 x 165 kW delivered.
# Bollard thrust of one 165 kW propeller of D = 0.9 m:
#   the rule of thumb 10-13 kgf/kW for open fixed-pitch propellers: 16.2-21.0 kN;
#   Waertsilae's estimate T = k1 (D P_D)^(2/3) kN, k1 = 0.9, open propeller (Waertsilae
#   encyclopedia, "bollard pull"): 0.9 (0.9 * 165)^(2/3) = 25.2 kN (15.6 kgf/kW), above it.
#   We take 20.0 kN (12.4 kgf/kW), held at every speed (optimistic at speed: the thrust of
#   a fixed-power propeller falls with advance speed; at Fn 0.5 the two give 40 kN against
#   R = 23.7 kN).
# Astern: 0.6 of ahead, -12 kN (assumed: a fixed-pitch propeller designed for ahead gives
#   about 60-70 % astern).
# Propeller diameter D = 0.9 m = 0.68 T (assumed: tip at the baseline, z = 0.85 + 0.45 = 1.30 m).
# Thrust dynamics: time constant 2.0 s (of the 1-3 s range of diesel + fixed-pitch propeller
#   spin-up; assumed), rate 4 kN/s (idle to full thrust in 5 s; assumed).
#
# Rudders, one per demi-hull in the propeller's slipstream:
#   area, Det Norske Veritas' minimum A_R = T L / 100 (1 + 25 (B/L)^2) (quoted in Molland &
#   Turnock 2007, "Marine Rudders and Control Surfaces"), per demi-hull with B = B_h:
#   1.33 * 18 / 100 * (1 + 25 (1.70972/18)^2) = 0.2934 m^2;
#   span b = D = 0.9 m (the rudder spans the slipstream), chord c = A_R / b = 0.326 m,
#   aspect ratio Lambda = b / c = 2.761;
#   lift slope, Helmbold's C_L_delta = 2 pi Lambda / (2 + sqrt(Lambda^2 + 4)) = 3.2069 /rad;
#   stall: C_L,max = 1.3 (assumed, of the 1.2-1.5 measured for such rudders in and out of a
#   slipstream, Molland & Turnock 2007) at delta_stall = 1.3 / 3.2069 = 0.40538 rad (23.2 deg);
#   the lift is held at its stall value beyond it;
#   lift Y = 1/2 rho A_R C_L_delta delta V_R^2, V_R^2 = u_R^2 + 8 T / (rho pi D^2) (momentum
#   theory of the slipstream, Fossen 2021 ch. 9); induced drag neglected;
#   angle +-35 deg = +-0.610865 rad (the conventional hard-over); rate from SOLAS II-1
#   reg. 29.3.2 (35 deg one side to 30 deg the other in 28 s): 65 deg / 28 s = 2.32 deg/s =
#   0.040517 rad/s; time constant 0.5 s (assumed; the rate limit dominates);
#   centre of effort 0.55 m (0.6 D) aft of the propeller, x = -8.55 m, at its shaft height.
#
# Bow tunnel thruster, in the starboard demi-hull (y does not enter the wrench of a side force):
#   power 0.7 kW per m^2 of lateral windage (Waertsilae encyclopedia, "bow thruster": ferries
#   average 0.54 kW/m^2, tending to 0.6-0.8): 0.7 * 54.38 = 38.1 kW;
#   thrust at 12 kgf/kW: 38.1 * 12 * 9.81 = 4.48 kN -> +-4.5 kN (cross-check: Waertsilae's
#   bollard estimate with a 0.4 m tunnel, 0.9 (0.4 * 38.1)^(2/3) = 5.5 kN);
#   speed loss: the force falls as 1 / (1 + (u / u_half)^2), u_half = 4 kn = 2.058 m/s where a
#   bow thruster's turning moment has halved (Chislett & Bjorheden 1967, Int. Shipbuilding
#   Progress 14(156), model tests of a bow thruster; Waertsilae: worst at 4-6 kn); the
#   recovery they measure beyond ~ 6 kn is neglected (conservative);
#   time constant 1.0 s, rate 1.8 kN/s (full ahead to full reverse in 5 s; assumed, electric
#   drive); x = +7.0 m (2 m aft of the stem, where the hull is deep enough; assumed),
#   z = 0.8 m (tunnel axis 0.6 T deep; assumed).
#
# Roll fins, one on the outboard bilge of each demi-hull, horizontal, lift up (-z) at
# positive angle: a heave force and a roll moment K = y Z (no pitch at x = 0):
#   area 0.8 m^2 each: span 0.8 m, chord 1.0 m (assumed; span kept near half the demi-hull
#   beam; the tips stand 0.8 m outside the beam, as retractable yacht fins do);
#   effective aspect ratio 2 b / c = 1.6 (the hull a reflection plane), Helmbold's
#   C_L_alpha = 2 pi 1.6 / (2 + sqrt(1.6^2 + 4)) = 2.2040 /rad;
#   stall and maximum angle 25 deg = 0.436332 rad (C_L = 0.96);
#   rate 25 deg/s = 0.436332 rad/s (20-30 deg/s, Perez & Blanke 2012, "Ship roll damping
#   control", Annual Reviews in Control 36); time constant 0.1 s (assumed, hydraulic);
#   centre of pressure at mid-span, y = +-(s/2 + B_h/2 + 0.4) = +-3.495 m, z = 1.0 m (bilge).
#   What they can do: the pair at full angle gives a roll moment
#   2 * 1/2 rho A C_L_alpha alpha_max u^2 y = 2.69 kN m at 1 m/s, 24.2 kN m at 3 m/s,
#   a steady heel of 0.07 deg and 0.60 deg against rho g nabla GM_T = 2.30e6 N m/rad.

actuators:
  - name: port
    kind: propeller_rudder
    position: [-8.0, -2.24014, 0.85]        # propeller: 1 m forward of the transom, shaft at T - D/2 - 0.03
    propeller_diameter: 0.9                 # m, D (above)
    rudder_position: [-8.55, -2.24014, 0.85]  # rudder's centre of effort, 0.6 D aft of the propeller
    rudder_area: 0.2934                     # m^2, DNV A_R per demi-hull (above)
    lift_slope: 3.2069                      # 1/rad, Helmbold, Lambda = 2.761
    stall_angle: 0.40538                    # rad, C_L,max 1.3 / C_L_delta
    thrust: {min: -12000.0, max: 20000.0, time_constant: 2.0, max_rate: 4000.0}   # N, s, N/s
    angle: {min: -0.610865, max: 0.610865, time_constant: 0.5, max_rate: 0.040517}  # rad, s, rad/s (SOLAS)
  - name: starboard
    kind: propeller_rudder
    position: [-8.0, 2.24014, 0.85]
    propeller_diameter: 0.9
    rudder_position: [-8.55, 2.24014, 0.85]
    rudder_area: 0.2934
    lift_slope: 3.2069
    stall_angle: 0.40538
    thrust: {min: -12000.0, max: 20000.0, time_constant: 2.0, max_rate: 4000.0}
    angle: {min: -0.610865, max: 0.610865, time_constant: 0.5, max_rate: 0.040517}
  - name: bow
    kind: tunnel
    position: [7.0, 2.24014, 0.8]           # starboard demi-hull, 2 m aft of the stem
    speed_loss_half_speed: 2.058            # m/s, 4 kn (Chislett & Bjorheden 1967)
    thrust: {min: -4500.0, max: 4500.0, time_constant: 1.0, max_rate: 1800.0}     # N, s, N/s
  - name: fin_port
    kind: fin
    position: [0.0, -3.495, 1.0]            # centre of pressure, outboard bilge of the port hull
    lift_direction: [0.0, 0.0, -1.0]        # up at positive angle
    fin_area: 0.8                           # m^2 (assumed, above)
    lift_slope: 2.2040                      # 1/rad, Helmbold, effective aspect ratio 1.6
    stall_angle: 0.436332                   # rad, 25 deg
    angle: {min: -0.436332, max: 0.436332, time_constant: 0.1, max_rate: 0.436332}  # rad, s, rad/s (25 deg/s)
  - name: fin_starboard
    kind: fin
    position: [0.0, 3.495, 1.0]
    lift_direction: [0.0, 0.0, -1.0]
    fin_area: 0.8
    lift_slope: 2.2040
    stall_angle: 0.436332
    angle: {min: -0.436332, max: 0.436332, time_constant: 0.1, max_rate: 0.436332}
