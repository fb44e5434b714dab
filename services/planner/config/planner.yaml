# trustfly-planner core configuration (paper sec. 5; SPEC 3.5).
# Every key carries its unit; see services/planner/README.md for why each value was chosen.
planner:
  mode: trust_aware                  # trust_aware | trust_unaware (w_T = 0, Delta lambda = 0)
  max_operator_velocity_mps: 2.0     # |v_x| of u_h is clamped to this (SPEC 3.5)
  human_primitive_duration_s: 2.0    # T_h of gamma_uh (eq. 21)
  brake_duration_min_s: 0.6          # shortest braking trajectory tried (last fallback)
  emergency_brake: true              # no brake passes the hard check: publish the one with the
                                     # largest min ESDF distance (never keep the old plan)
  ground_z_m: 0.0                    # the ground plane: the ESDF holds the trees only, so the
                                     # planner adds the ground to J_o and to brake clearances
  brakeable_within_s: 1.0            # a shorter plan must end where a checked brake is safe
                                     # (else brake now); 0 = off

  escape:                            # at rest with no safe candidate: back away, nose held,
    speed_mps: 0.25                  # to the most open spot in reach (0 = brake and wait);
                                     # below simulator yaw_follow_min_speed_mps (0.3) so the
                                     # nose keeps its heading
    max_start_speed_mps: 0.3         # from a start this slow and not moving forwards
    min_forward_command_mps: 0.1     # while the stick asks forwards at least this fast (a
                                     # centred stick holds still: brake and hover)

  safety:                            # hard check of every primitive and of what is published
    vehicle_radius_m: 0.2
    safety_margin_m: 0.1             # covers the motion between two samples
    min_altitude_m: 0.3
    max_altitude_m: 2.7
    max_velocity_mps: 2.5
    max_acceleration_mps2: 6.0
    max_jerk_mps3: 60.0
    local_map_half_extent_xy_m: 6.0  # local map range: box around the start (ESDF window 12.8 m)
    check_dt_s: 0.05
    check_dynamics: true

  tree:                              # Table 1 and Algorithm 1
    yaw_rate_min_radps: -0.75
    yaw_rate_max_radps: 0.75
    yaw_rate_count: 15
    vertical_velocity_min_mps: -0.75
    vertical_velocity_max_mps: 0.75
    vertical_velocity_count: 3
    duration_min_s: 0.3
    duration_max_s: 1.5
    duration_count: 5
    expansion_children: 1            # k lowest-f_c children expanded (SPEC 3.5)
    max_nodes: 1000                  # node budget (root included)
    max_depth: 4                     # primitives per candidate
    expansion_range_m: 5.0           # nodes farther than this from the start are not expanded

  selection:                         # eq. (25)
    current_trajectory_weight_per_m: 1.0   # w_L
    human_primitive_weight_per_m: 2.0      # w_U
    trust_weight: 8.0                      # w_T = w_U x 0.1 m / 0.025: the median spread of
                                           # T(xi) over the evaluated candidates (0.025, dense
                                           # forest) is worth 0.1 m of Frechet distance to the
                                           # pilot's primitive (services/planner/README.md)
    frechet_dt_s: 0.1
    current_trajectory_horizon_s: 2.0
    max_trust_evaluations: 200
    trust_sample_dt_s: 0.05

  optimizer:                         # eqs. (26)-(36)
    enabled: true
    pieces_per_primitive: 2
    samples_per_piece: 8             # kappa_i
    obstacle_threshold_m: 0.5        # Xi_thr
    energy_weight: 1.0               # lambda_e
    feasibility_weight: 1000.0       # lambda_d
    altitude_weight: 10000.0         # lambda_z (altitude band, our addition)
    altitude_margin_m: 0.1
    ground_threshold_m: 0.5          # Xi_thr of the ground plane in J_o (fixed: not trust-dependent)
    feasibility_fraction: 0.9        # 90 % of the limits (sec. 5.2.4)
    max_iterations: 60
    memory: 8
    gradient_tolerance: 1.0e-5

  trust_weights:                     # eqs. (37)-(38)
    time_weight_base: 10.0           # lambda_t0
    time_weight_gain: 20.0           # Lambda_t
    time_weight_slope: 20.0          # k1
    obstacle_weight_base: 10000.0    # lambda_o0
    obstacle_weight_gain: 30000.0    # Lambda_o (> Lambda_t)
    obstacle_weight_slope: 20.0      # k2
    trust_low: 0.6                   # T_L
    trust_high: 0.9                  # T_H
    safety_distance_gain_m: 0.3      # Delta_Xi: Xi_thr = obstacle_threshold_m + Delta_Xi /
                                     # (1 + exp(k2 (T - T_L))); 0.5 m at high trust, 0.8 m at low
