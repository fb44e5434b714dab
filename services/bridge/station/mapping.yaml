# The pilot station's input mapping: which gamepad axis, button and key commands what. The
# build converts it to mapping.json (tools/mapping_to_json.py: unknown keys, missing keys and
# out-of-range values are errors naming the key); trustfly-bridge serves it beside the page.
# Commands are m/s and rad/s; trustfly-operator clamps them to its limits
# (services/operator/config/operator.yaml: forward 0..2 m/s, yaw rate ±1 rad/s, vertical
# ±0.75 m/s) and counts a change of the held command beyond its dead band as one input.
send_rate_hz: 20              # [Hz] Twists per second while an input is active (10..20)
gamepad:                      # the browser Gamepad API, "standard" mapping
  deadman:                    # held: the sticks fly; released: one zero Twist, stick centred
    button: 7                 # buttons[7] = right trigger (6 left trigger, 4/5 bumpers)
    min_value: 0.5            # [0..1] held when the button's value is at least this
  dead_zone: 0.1              # [0..1) deflections up to this read 0; beyond, rescaled to 0..1
  step: 0.05                  # (0..1] deflections are rounded to this: a resting thumb does not
                              # stream new inputs
  forward:  {axis: 1, full_scale: -2.0}   # left stick up (axes[1] = -1): 2 m/s forward
  yaw_rate: {axis: 0, full_scale: -1.0}   # left stick left (axes[0] = -1): +1 rad/s, a left turn
  vertical: {axis: 3, full_scale: -0.75}  # right stick up (axes[3] = -1): climb 0.75 m/s
keyboard:                     # held keys (keydown / keyup); opposite keys cancel
  forward_mps: 1.5            # [m/s] forward / backward (the operator clamps backward to 0)
  yaw_rate_radps: 0.6         # [rad/s] left (+) / right (-)
  vertical_mps: 0.5           # [m/s] up / down
  keys:                       # KeyboardEvent.code values, one or a list per action
    forward: [KeyW, ArrowUp]
    backward: [KeyS, ArrowDown]
    left: [KeyA, ArrowLeft]
    right: [KeyD, ArrowRight]
    up: KeyR
    down: KeyF
