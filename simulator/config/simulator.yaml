# trustfly simulator core defaults (simulator/include/trustfly/simulator/*.hpp hold the same
# values as struct defaults). Every key carries its unit in its name; unknown keys, wrong types
# and out-of-range values are errors naming the key.
simulator:
  physics_rate_hz: 1000.0          # [Hz] RK4 physics + controller rate, >= 500
  start_position_m: [1.5, 0.0, 1.0]  # [m] world frame, hover start (inside the start zone)
  start_yaw_rad: 0.0               # [rad] heading at start (0 = +x, towards the goal)
  check_ground_contact: true       # touching z = 0 raises a collision event (tree_index -1)

  quadrotor:
    mass_kg: 1.0                   # [kg]
    inertia_kgm2: [0.0075, 0.0075, 0.0130]  # [kg m^2] diagonal of the body inertia
    arm_length_m: 0.17             # [m] centre to rotor axis, X configuration
    thrust_coeff_n_per_radps2: 6.5e-6    # [N/(rad/s)^2] rotor thrust = k_f w^2 (T/W = 2.65)
    torque_coeff_nm_per_radps2: 1.0e-7   # [N m/(rad/s)^2] rotor drag torque = k_m w^2
    motor_time_constant_s: 0.02    # [s] first-order rotor speed lag
    min_rotor_speed_radps: 50.0    # [rad/s] idle speed (rotors never stop in flight)
    max_rotor_speed_radps: 1000.0  # [rad/s] saturation
    linear_drag_nspm: 0.10         # [N s/m] linear aerodynamic drag, world frame
    body_radius_m: 0.18            # [m] collision sphere; the planner inflates by the same value
    gravity_mps2: 9.81             # [m/s^2]

  controller:                      # SE(3) geometric controller (Lee et al. 2010)
    position_gain_per_s2: 16.0     # [1/s^2] k_x / mass
    velocity_gain_per_s: 8.0       # [1/s]   k_v / mass
    attitude_gain_per_s2: 400.0    # [1/s^2] k_R / inertia, roll and pitch
    rate_gain_per_s: 32.0          # [1/s]   k_Omega / inertia, roll and pitch
    yaw_gain_per_s2: 36.0          # [1/s^2] k_R / inertia, yaw
    yaw_rate_gain_per_s: 12.0      # [1/s]   k_Omega / inertia, yaw
    yaw_follow_min_speed_mps: 0.3  # [m/s] below this reference speed the yaw is held...
    hover_yaw_follows_operator: true  # ...and turns at the operator's yaw-rate command
    max_tilt_rad: 0.9              # [rad] limit of the commanded thrust tilt
    drag_feedforward: true         # add linear_drag_nspm * v_ref to the commanded force

  failsafe:                        # braking reference when no valid trajectory covers now
    brake_max_deceleration_mps2: 3.5     # [m/s^2]
    brake_max_jerk_mps3: 12.0            # [m/s^3]
    brake_velocity_gain_per_s: 2.0       # [1/s] k_v
    brake_acceleration_gain_per_s: 8.0   # [1/s] k_a (= 4 k_v: critically damped)
    settle_speed_mps: 0.01               # [m/s] below this (and the next) -> hover
    settle_acceleration_mps2: 0.05       # [m/s^2]

  depth_sensor:                    # forward pinhole depth camera, analytic ray casting
    horizontal_fov_deg: 90.0       # [deg]
    vertical_fov_deg: 60.0         # [deg]
    width_px: 160                  # [px] columns
    height_px: 96                  # [px] rows (160 x 96 = 15360 rays)
    max_range_m: 10.0              # [m] Euclidean range; no point beyond it is returned
    rate_hz: 15.0                  # [Hz] frame rate (the service schedules captures)
    noise_stddev_m: 0.01           # [m] Gaussian range noise (seeded, portable PRNG)
    noise_seed: 1                  # [-]
    offset_m: [0.10, 0.0, 0.0]     # [m] camera centre in the body frame (FLU)
    follow_body_tilt: false        # false: gimbal-level camera (vehicle yaw only)
