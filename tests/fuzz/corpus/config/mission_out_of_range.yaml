mission:
  state_period_s: -5
