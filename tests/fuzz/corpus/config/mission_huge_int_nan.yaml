mission:
  cycle_every_states: 99999999999999999999
  timeout_s: .nan
