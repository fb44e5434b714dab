// A Foxglove WebSocket client (subprotocol foxglove.websocket.v1, the public spec in
// docs/spec.md of foxglove/ws-protocol), the part the station needs: serverInfo, advertise,
// subscribe, Message Data and Time frames from the server; client advertise and client Message
// Data to it. Reconnects by itself after a lost connection.

const SUBPROTOCOL = "foxglove.websocket.v1";
const OP_MESSAGE_DATA = 0x01;
const OP_TIME = 0x02;
const OP_CLIENT_MESSAGE_DATA = 0x01;

export class FoxgloveClient {
  // url: ws://host:port; handlers: {open(serverInfo), close(), advertise(channels),
  // message(channel, timestampNs, bytes), time(timestampNs), status(msg)}.
  constructor(url, handlers, { reconnectDelayMs = 1000 } = {}) {
    this.url = url;
    this.handlers = handlers;
    this.reconnectDelayMs = reconnectDelayMs;
    this.channels = new Map();        // channel id -> advertised channel
    this.subscriptions = new Map();   // subscription id -> channel
    this.nextSubscriptionId = 1;
    this.nextClientChannelId = 1;
    this.serverInfo = null;
    this.ws = null;
    this.stopped = false;
    this.connect();
  }

  get connected() {
    return this.ws !== null && this.ws.readyState === WebSocket.OPEN && this.serverInfo !== null;
  }

  connect() {
    const ws = new WebSocket(this.url, [SUBPROTOCOL]);
    ws.binaryType = "arraybuffer";
    this.ws = ws;
    ws.onmessage = (event) => {
      if (typeof event.data === "string") this.onText(event.data);
      else this.onBinary(new DataView(event.data));
    };
    ws.onclose = () => {
      const wasOpen = this.serverInfo !== null;
      this.serverInfo = null;
      this.channels.clear();
      this.subscriptions.clear();
      if (this.ws === ws) this.ws = null;
      if (wasOpen) this.handlers.close?.();
      if (!this.stopped) setTimeout(() => this.connect(), this.reconnectDelayMs);
    };
  }

  close() {
    this.stopped = true;
    this.ws?.close();
  }

  onText(text) {
    let msg;
    try {
      msg = JSON.parse(text);
    } catch {
      return;
    }
    switch (msg.op) {
      case "serverInfo":
        this.serverInfo = msg;
        this.handlers.open?.(msg);
        break;
      case "advertise":
        for (const ch of msg.channels) this.channels.set(ch.id, ch);
        this.handlers.advertise?.(msg.channels);
        break;
      case "unadvertise":
        for (const id of msg.channelIds) this.channels.delete(id);
        break;
      case "status":
        this.handlers.status?.(msg);
        break;
      default:
        break;
    }
  }

  onBinary(view) {
    if (view.byteLength < 1) return;
    const op = view.getUint8(0);
    if (op === OP_MESSAGE_DATA && view.byteLength >= 13) {
      const channel = this.subscriptions.get(view.getUint32(1, true));
      if (!channel) return;
      const timestampNs = view.getBigUint64(5, true);
      const bytes = new Uint8Array(view.buffer, view.byteOffset + 13, view.byteLength - 13);
      this.handlers.message?.(channel, timestampNs, bytes);
    } else if (op === OP_TIME && view.byteLength >= 9) {
      this.handlers.time?.(view.getBigUint64(1, true));
    }
  }

  send(obj) {
    if (this.ws?.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(obj));
    return true;
  }

  // Subscribes to an advertised channel; returns the subscription id.
  subscribe(channel) {
    const id = this.nextSubscriptionId++;
    this.subscriptions.set(id, channel);
    this.send({ op: "subscribe", subscriptions: [{ id, channelId: channel.id }] });
    return id;
  }

  // Announces a channel this client publishes on; returns its client channel id.
  advertise({ topic, encoding, schemaName }) {
    const id = this.nextClientChannelId++;
    this.send({ op: "advertise", channels: [{ id, topic, encoding, schemaName }] });
    return id;
  }

  // One client Message Data frame: opcode 0x01, u32 client channel id, payload. False when the
  // socket is not open (nothing is queued for later).
  sendMessage(clientChannelId, payload) {
    if (!this.connected) return false;
    const frame = new Uint8Array(5 + payload.byteLength);
    const view = new DataView(frame.buffer);
    view.setUint8(0, OP_CLIENT_MESSAGE_DATA);
    view.setUint32(1, clientChannelId, true);
    frame.set(payload, 5);
    this.ws.send(frame);
    return true;
  }
}
