// Sends the operator's stick to /cmd_vel through the bridge (client advertise, encoding json,
// geometry_msgs/msg/Twist): every 1 / send_rate_hz s while an input is active (a key held, or
// the gamepad's deadman), one zero Twist when it stops being active (keys released, deadman
// released, gamepad unplugged, page hidden), then nothing. Closing the page (pagehide) or
// losing the connection sends nothing more: trustfly-operator centres the stick itself after
// cmd_vel.silence_timeout_s (0.5 s) without a Twist.
//
// The log keeps every distinct command sent, in order, as runs of equal consecutive Twists:
// what the operator's input counter (a change of the held command beyond its dead band) sees.

const MAX_LOG = 20000;

export class Commander {
  // client: FoxgloveClient; poll(): {active, source, command}; simTimeS(): latest /clock.
  constructor(client, rateHz, poll, simTimeS) {
    this.client = client;
    this.poll = poll;
    this.simTimeS = simTimeS;
    this.periodMs = 1000 / rateHz;
    this.channelId = null;
    this.wasActive = false;
    this.commandsSent = 0;
    this.log = [];        // runs {t_ms, last_ms, sends, max_gap_ms, sim_time_s, source, linear_x, angular_z, linear_z} and {gap, t_ms}
    this.current = null;  // the command in force, for the display
    this.unloading = false;
    this.timer = setInterval(() => this.tick(), this.periodMs);
    // Closing: nothing more is sent (a zero might or might not leave before the socket closes).
    window.addEventListener("pagehide", () => {
      this.unloading = true;
      clearInterval(this.timer);
    });
  }

  // The bridge accepted the connection: announce /cmd_vel. A reconnect is a gap in the log
  // (the operator has centred the stick meanwhile).
  onConnected() {
    this.channelId = this.client.advertise({
      topic: "/cmd_vel",
      encoding: "json",
      schemaName: "geometry_msgs/msg/Twist",
    });
    if (this.log.length > 0) this.pushLog({ gap: "reconnect", t_ms: performance.now() });
  }

  onDisconnected() {
    this.channelId = null;
  }

  // Called by the timer and at once on every key change, so a release is sent without delay.
  tick() {
    const { active, source, command } = this.poll();
    if (active) {
      this.send(command, source);
    } else if (this.wasActive) {
      this.send({ forward_mps: 0, yaw_rate_radps: 0, vertical_mps: 0 }, source);
    }
    this.wasActive = active;
    this.current = active ? command : null;
  }

  send(c, source) {
    if (this.channelId === null || this.unloading) return false;
    const twist = {
      linear: { x: c.forward_mps, y: 0, z: c.vertical_mps },
      angular: { x: 0, y: 0, z: c.yaw_rate_radps },
    };
    if (!this.client.sendMessage(this.channelId, new TextEncoder().encode(JSON.stringify(twist)))) {
      return false;
    }
    this.commandsSent += 1;
    const now = performance.now();
    const last = this.log[this.log.length - 1];
    if (last && !last.gap && last.linear_x === c.forward_mps && last.angular_z === c.yaw_rate_radps &&
        last.linear_z === c.vertical_mps) {
      last.max_gap_ms = Math.max(last.max_gap_ms, now - last.last_ms);
      last.last_ms = now;
      last.sends += 1;
    } else {
      this.pushLog({ t_ms: now, last_ms: now, sends: 1, max_gap_ms: 0, sim_time_s: this.simTimeS(),
                     source, linear_x: c.forward_mps, angular_z: c.yaw_rate_radps,
                     linear_z: c.vertical_mps });
    }
    return true;
  }

  pushLog(entry) {
    if (this.log.length >= MAX_LOG) this.log.shift();
    this.log.push(entry);
  }

  distinctCommands() {
    return this.log.filter((e) => !e.gap).length;
  }
}
