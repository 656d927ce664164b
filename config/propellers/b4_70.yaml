# Wageningen B4-70 propeller, P/D about 1.0: four-quadrant open-water characteristics.
# C_T(beta) = sum_k a_t[k] cos(k beta) + b_t[k] sin(k beta), C_Q likewise (MODEL.md M9), k = 0..20,
# beta = atan2(u_a, 0.7 R omega) (M6); thrust and torque by M7-M8, K_T and K_Q by M10.
# Source: 21-harmonic Fourier coefficients in the form of van Lammeren, van Manen & Oosterveld (1969),
# "The Wageningen B-screw series", Trans. SNAME 77, as used by O. N. Smogeli (2006), "Control of marine
# propellers: from normal to extreme conditions", PhD thesis, NTNU; carried over from
# shared/reference/four_quadrant_b4_70.tsv.
# Check values: beta = 0 -> C_T = 0.2344, K_T = 0.4451, K_Q = 0.0666; beta = pi -> C_T = -0.1828 and,
# with omega < 0 at J = 0, K_T = +0.3471, K_Q = +0.0628; forward J = 0.5 -> K_T = 0.2598, K_Q = 0.04267.
# Diameter 0.25 m as the propeller of the 001 rig (Table I); fresh water.
diameter: 0.25            # D [m]
water_density: 1000.0     # rho [kg/m^3]
four_quadrant:
  a_t: [2.5350e-02, 1.7820e-01, 1.4674e-02, 2.8054e-02, -1.6328e-02, -5.3041e-02, 6.0605e-04, 3.6823e-02, -2.5429e-03, -1.7680e-02, 2.7331e-03, 2.1436e-02, -2.4782e-03, 1.2317e-03, 5.0980e-03, 7.8076e-03, -3.7816e-03, 3.5353e-03, 5.3014e-03, 2.1940e-03, -2.8306e-03]
  b_t: [0.0000e+00, -7.4777e-01, -1.3822e-02, 1.0077e-01, -1.1318e-02, 4.7186e-02, 1.0666e-02, -9.0239e-03, -7.8452e-03, 2.3941e-02, 8.0787e-03, -1.4942e-04, -3.1925e-03, 9.2620e-03, 1.5527e-03, -6.5683e-03, -6.1655e-04, 5.1033e-03, -6.0263e-04, -8.2244e-03, -6.3789e-04]
  a_q: [2.4645e-03, 2.6718e-02, 1.6056e-03, 6.5822e-03, -2.2497e-03, -7.8062e-03, 2.4126e-04, 6.1475e-03, -1.6065e-03, -3.3291e-03, 1.2311e-03, 3.1123e-03, -1.2559e-03, 1.3948e-03, 8.8397e-04, 5.0358e-05, -7.9990e-04, 1.3345e-03, 1.1928e-03, -1.3556e-04, -7.0825e-04]
  b_q: [0.0000e+00, -1.1081e-01, 1.5909e-04, 1.6455e-02, -2.0601e-03, 8.5343e-03, 8.7856e-04, -3.1327e-03, -9.6650e-04, 4.3190e-03, 1.2453e-03, 9.5986e-05, -7.9986e-04, 1.5073e-03, 2.4595e-04, -1.6918e-03, 5.1603e-04, 1.1504e-03, -4.7976e-04, -1.4566e-03, 2.3280e-04]
