simulator:
  start_position_m: [1.0, 2.0]
  quadrotor: {mass_kg: 1e400}
