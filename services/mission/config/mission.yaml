# The closed loop's timing (services/mission, docs/loop.md). Sim time throughout.
mission:
  state_period_s: 0.01        # vehicle state and /clock tick (100 Hz)
  cycle_every_states: 5       # every 5th state tick (20 Hz): depth frame, ESDF, trust sample,
                              # pilot update, planning cycle
  timeout_s: 300.0            # an unfinished mission stops here (reached_goal = false). Long
                              # enough that no flight of the study is cut short (dense flights:
                              # median ~90 s, slowest ~175 s), so durations are not censored
  replan_latency_s: 0.03      # the planner plans from its current trajectory at now + this, so a
                              # new plan joins the old one smoothly even when it arrives late
  max_esdf_age_s: 0.3         # the planner refuses an ESDF older than this (vehicle then brakes)
