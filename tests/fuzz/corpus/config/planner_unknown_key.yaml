planner:
  bogus_key_m: 1.0
