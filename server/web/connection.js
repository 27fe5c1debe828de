// The WebSocket to legikd's /stream with automatic reconnection: exponential backoff from
// 0.5 s to 8 s (with jitter), reset once a session said hello.

const kMinDelayMs = 500;
const kMaxDelayMs = 8000;

export class StreamConnection {
  // onState(state, detail): "connecting" | "connected" | "reconnecting" (detail: seconds, attempt).
  // onMessage(msg): every parsed server message.
  constructor(url, { onState, onMessage }) {
    this.url = url;
    this.onState = onState;
    this.onMessage = onMessage;
    this.ws = null;
    this.attempt = 0;
    this.timer = null;
  }

  start() {
    this.open();
  }

  // Sends `obj` as JSON; false when not connected.
  send(obj) {
    if (!this.ws || this.ws.readyState !== WebSocket.OPEN) return false;
    this.ws.send(JSON.stringify(obj));
    return true;
  }

  open() {
    this.timer = null;
    this.onState("connecting", { attempt: this.attempt });
    const ws = new WebSocket(this.url, "legik.v1");
    this.ws = ws;
    ws.onmessage = (ev) => {
      let msg;
      try {
        msg = JSON.parse(ev.data);
      } catch {
        return;  // not ours to judge: the protocol is JSON; skip anything else
      }
      if (msg.op === "hello") {
        this.attempt = 0;
        this.onState("connected", {});
      }
      this.onMessage(msg);
    };
    ws.onclose = () => {
      if (this.ws !== ws) return;
      this.ws = null;
      this.schedule();
    };
    // An error is always followed by close, which reconnects.
    ws.onerror = () => {};
  }

  schedule() {
    const base = Math.min(kMaxDelayMs, kMinDelayMs * 2 ** this.attempt);
    const delay = base * (0.75 + 0.5 * Math.random());
    this.attempt += 1;
    this.onState("reconnecting", { seconds: delay / 1000, attempt: this.attempt });
    this.timer = setTimeout(() => this.open(), delay);
  }
}
