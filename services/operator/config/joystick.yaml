# trustfly-operator --pilot joystick: how a gamepad's axes and buttons become the stick command.
# Loaded by loadJoystickConfigFile (services/operator/core/src/joystick_config.cpp): unknown,
# ill-typed or out-of-range keys, unknown axis/button names, one controller axis on two command
# axes and deadman = turbo are errors naming the key. Omitted keys keep their defaults (these).
# Names are SDL's standard controller layout (Xbox-style; SDL maps other pads onto it):
#   axes:    leftx lefty rightx righty lefttrigger righttrigger
#   buttons: a b x y back guide start leftstick rightstick leftshoulder rightshoulder
#            dpup dpdown dpleft dpright misc1 paddle1 paddle2 paddle3 paddle4 touchpad
# SDL reports a stick pushed away from the pilot as negative y and pushed right as positive x;
# the command has omega > 0 = turn left, so all three default axes are inverted.
# The result is clamped to operator.yaml's operator.limits and counted with its dead_band.
joystick:
  axes:                       # Mode 2: left stick climb + yaw, right stick forward
    forward:
      axis: righty            # right stick pushed away: forward (pulled back: 0, v_x >= 0)
      inverted: true
    yaw:
      axis: leftx             # left stick right: turn right
      inverted: true
    climb:
      axis: lefty             # left stick pushed away: climb, pulled back: descend
      inverted: true
  buttons:
    deadman: leftshoulder     # LB: no command unless held; released: centred stick at once
    turbo: rightshoulder      # RB: forward speed x turbo_forward_scale while held ("none": off)
  dead_zone_fraction: 0.15    # [fraction of full travel] read as zero, the rest rescaled
  max_forward_mps: 1.0        # [m/s] full forward deflection
  turbo_forward_scale: 2.0    # [-] with turbo: 2.0 m/s, operator.limits.max_forward_mps
  max_yaw_rate_radps: 1.0     # [rad/s] full yaw deflection
  max_vertical_mps: 0.5       # [m/s] full climb deflection
