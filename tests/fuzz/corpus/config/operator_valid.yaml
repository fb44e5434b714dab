# trustfly-operator: settings of the human input sources (keyboard, /cmd_vel). Loaded by
# loadOperatorConfigFile (services/operator/core/src/operator_config.cpp): unknown, missing-typed
# or out-of-range keys are errors naming the key. Omitted keys keep their defaults.
# The synthetic pilot does not read this file: it takes the mission's pilot settings and
# profiles (loadMissionConfigs(--root): services/operator/config/pilots.yaml), so a distributed
# flight flies the very pilot the batch mission does.
operator:
  limits:
    min_forward_mps: 0.0     # [m/s] the planner's primitives fly forward only
    max_forward_mps: 2.0     # [m/s] paper sec. 6.1: maximum operator linear velocity
    max_yaw_rate_radps: 1.0  # [rad/s]
    max_vertical_mps: 0.75   # [m/s]
  dead_band:                 # a change smaller than this on every axis is not a new input
    forward_mps: 0.1
    yaw_rate_radps: 0.05
    vertical_mps: 0.05
  cmd_vel:
    silence_timeout_s: 0.5   # [s, wall clock] no Twist for this long -> stick centred
  keyboard:
    forward_step_mps: 0.25
    yaw_rate_step_radps: 0.25
    vertical_step_mps: 0.25
    min_step_scale: 0.5
    max_step_scale: 2.0
