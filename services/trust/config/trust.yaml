# trustfly-trust: MPD trust model parameters (paper eqs. (10)-(19), Table 2; SPEC 3.4).
# Every key is optional (defaults shown); unknown keys and out-of-range values are errors.
# Override on the command line with --set <section>.<key>=<value>, e.g.
#   trustfly-trust --replay in.csv --out out.csv --set human.rate_decrease=0.3
trust:
  sampling:
    sample_period_s: 0.05     # Δt between samples of S and F
    window_samples: 20        # N_w: EWMA window; a trust update every N_w samples (Δk = 1 s)
    ewma_decay: 0.8           # α of eq. (16), (0, 1]; smaller = recent samples weigh more
  performance:
    weight_safety: 0.5        # ω_S of eq. (17)
    weight_visibility: 0.5    # ω_F of eq. (17); ω_S + ω_F must be 1
  safety:
    gamma_s2pm: 2.0           # γ_s of eq. (12) [s^2/m] (multiplies v_d^2/(2Δd) in m/s^2)
    min_distance_m: 0.01      # ε: floor of Δd in eq. (12)
    approach_mode: approach_only  # approach_only: v_d <- max(v_d, 0) (SPEC 3.4); literal: (11) as printed
    zero_in_collision: true   # ESDF distance <= 0 (contact) gives S = 0
  visibility:
    spheres: 20               # N of eq. (13)
    rho: 0.8                  # ρ of eq. (13)
    range_m: 3.0              # L: target c = p + L (cos yaw, sin yaw, 0)
  capability:
    initial: 0.85             # C_m^m = C(0) of eq. (18), Table 2
    rate: 0.02                # α_m of eq. (18) (~50 s time constant at 1 update/s)
  human:
    trust_initial: 0.5        # α_h^C = T(0), Table 2
    performance_factor: 0.92  # α_h^P, Table 2
    rate_increase: 0.09       # α_h^+, Table 2
    rate_decrease: 0.42       # α_h^-, Table 2
    dead_band: 0.001          # |Δ*P| <= dead_band counts as Δ*P = 0 in eq. (7)
  prediction:
    # How the planner's forward prediction (T(ξ) of eq. (25), predictAverageTrust on the ESDF
    # grid) evaluates S and F. fast: the visibility spheres read in float, 16 samples per vector,
    # polynomial sin/cos/exp (AVX-512F CPUs; elsewhere it runs exact); |T(ξ) fast - exact|
    # measured <= 3e-8, asserted <= 2e-7 (tests/unit/trust/test_trust_fast_prediction.cpp).
    # exact: bit-identical to the online filter's sampling. The trust service itself is always
    # exact.
    mode: fast                # fast | exact
