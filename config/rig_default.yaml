# Default simulated rig: the coherent parameter set of docs/design.md §4 (a stand-in
# for the paper's Bosch-valve axis; the paper gives no hydraulic numbers). SI units,
# the unit is part of every key name.
supply:
  supply_pressure_pa: 7.0e+6        # 70 bar
  tank_pressure_pa: 0.0
  pressure_clamp_below_tank_pa: 1.0e+5   # chambers clamped to [tank - 1 bar, ...]
  pressure_clamp_factor: 1.3             # ... and to 1.3 x supply
cylinder:
  piston_area_m2: 8.04e-4           # bore 32 mm
  annulus_area_m2: 4.90e-4          # bore 32 mm, rod 20 mm
  stroke_m: 0.60
  start_position_m: 0.15
  dead_volume_a_m3: 6.0e-5
  dead_volume_b_m3: 6.0e-5
  bulk_modulus_pa: 1.0e+9           # effective, oil + hoses
  internal_leakage_m3_per_s_pa: 2.0e-13
valve:
  flow_coefficient_m3_per_s_sqrt_pa: 2.14e-7   # 24 l/min at 35 bar per edge
  overlap: 0.01                     # fraction of full spool stroke (dead zone)
  leakage_opening: 0.005            # equivalent opening of every edge at null
  smoothing_pressure_pa: 2.0e+5     # delta of the smooth signed root, 2 bar
  spool_frequency_hz: 60.0
  spool_damping: 0.7
link:
  mass_kg: 25.0
  viscous_friction_n_s_per_m: 1000.0
  end_stop_stiffness_n_per_m: 1.0e+7
  end_stop_damping_n_s_per_m: 5.0e+3
pendulum:
  mass_kg: 2.0
  cg_distance_m: 0.40               # hook -> centre of gravity
  inertia_cg_kg_m2: 0.0676          # about the CG: omega_n = 4.50 rad/s
  gravity_m_per_s2: 9.81
potentiometers:
  link:
    bits: 12
    range_min_m: -0.034             # 0.668 m over 4096 counts = 0.163 mm/count
    range_max_m: 0.634
    gain_error: 0.0                 # relative, 0.01 = reads 1 % long
    offset_m: 0.0
    noise_counts_rms: 0.5
  swing:
    bits: 12
    range_min_rad: -2.8597          # 327.7 deg over 4096 counts = 0.08 deg/count
    range_max_rad: 2.8597
    gain_error: 0.0
    offset_rad: 0.0
    noise_counts_rms: 0.5
integration:
  substeps_per_tick: 4              # RK4 substeps per control tick
