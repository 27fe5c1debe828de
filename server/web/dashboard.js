// legikd live dashboard: one WebSocket to /stream (docs/stream-protocol.md), drawn with canvas.
// Frames are kept as they arrive and drawn once per animation frame. Every subject of the stream
// is drawn in its colour; the subject picker narrows the planes and the error table to one.

import { StreamConnection } from "./connection.js";
import { ErrorPlot } from "./error_plot.js";
import { PlaneView } from "./planes.js";
import { Subjects } from "./subjects.js";

const kErrorWindowSeconds = 10;
const kDisplayRateHz = 60;       // asked of the server; the source may be faster
const kReplayPollMs = 2000;      // re-reads the replay state (another client may steer it)
const kTextRefreshMs = 250;

const $ = (id) => document.getElementById(id);
const setText = (id, text) => { $(id).textContent = text; };
const fmt1 = (v) => (typeof v === "number" ? v.toFixed(1) : "–");

function quantile(sorted, q) {
  if (sorted.length === 0) return NaN;
  return sorted[Math.min(sorted.length - 1, Math.floor(q * sorted.length))];
}

class Dashboard {
  constructor() {
    const url = `${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/stream`;
    setText("stream-url", url);
    setText("error-window", String(kErrorWindowSeconds));
    this.planes = new PlaneView({ sagittal: $("plane-sagittal"), coronal: $("plane-coronal"),
      transverse: $("plane-transverse") });
    this.errors = new ErrorPlot($("error-plot"), document.querySelector("#errors tbody"), kErrorWindowSeconds);
    this.subjects = new Subjects();
    this.conn = new StreamConnection(url, {
      onState: (state, detail) => this.onState(state, detail),
      onMessage: (msg) => this.onMessage(msg),
    });
    this.resetSession();
    this.bindControls();
    this.lastText = 0;
    requestAnimationFrame((t) => this.render(t));
    setInterval(() => this.pollReplay(), kReplayPollMs);
    this.conn.start();
  }

  resetSession() {
    this.latest = null;
    this.framesReceived = 0;
    this.prevSeq = null;
    this.prevSourceFrame = null;
    this.divisor = 1;
    this.frameGaps = 0;
    this.seqGaps = 0;
    this.calibrating = false;
    this.arrivals = [];       // ms (performance.now) of recent frames
    this.pageLatencyMs = [];  // [arrival ms, publish -> page ms]
    this.replay = null;
    this.seeking = false;
    this.errors.reset();
    this.subjects.reset();
    this.picked = null;       // the subject picked (null: all)
    this.models = new Map();  // subject -> the model its chains run
  }

  onState(state, detail) {
    const badge = $("conn-state");
    badge.dataset.state = state;
    if (state === "reconnecting") {
      badge.textContent = `reconnecting in ${detail.seconds.toFixed(1)} s (attempt ${detail.attempt})`;
    } else {
      badge.textContent = state;
    }
  }

  onMessage(msg) {
    switch (msg.op) {
      case "hello": return this.onHello(msg);
      case "frame": return this.onFrame(msg);
      case "subjects": return this.onSubjects(msg);
      case "stats": return this.onStats(msg);
      case "subscribed": this.divisor = msg.divisor || 1; return undefined;
      case "replay": return this.onReplay(msg);
      case "algorithms": return this.onAlgorithms(msg);
      case "error": return this.onError(msg);
      default: return undefined;  // unknown messages are ignored (protocol rule)
    }
  }

  onHello(hello) {
    this.resetSession();
    this.hello = hello;
    setText("server-name", hello.server || "");
    setText("session", `session ${hello.session}`);
    setText("last-message", "");
    const src = hello.source || {};
    setText("source-kind", src.kind || "–");
    setText("source-name", src.name || "–");
    setText("source-rate", src.rate_hz ? `${src.rate_hz} Hz` : "–");
    const natnet = src.kind === "natnet";
    $("natnet-label").hidden = !natnet;
    $("natnet-version").hidden = !natnet;
    // legikd names a NatNet source "<app> <version> NatNet <x.y> @ <server>".
    const named = /NatNet (\d+(?:\.\d+)*)/.exec(src.name || "");
    setText("natnet-version", src.natnet_version || (named ? named[1] : "–"));
    this.planes.setUp(hello.up);
    this.subjects.update(hello.subjects);
    this.showSubjects();
    this.showChainAlgorithms(hello.chains || []);
    $("replay-panel").hidden = true;
    $("algorithm-panel").hidden = true;
    this.conn.send({ op: "subscribe", rate_hz: kDisplayRateHz, stats: true });
    this.conn.send({ op: "algorithms" });
    if (!natnet) this.conn.send({ op: "replay" });
  }

  onFrame(frame) {
    const now = performance.now();
    this.latest = frame;
    this.framesReceived += 1;
    this.arrivals.push(now);
    if (this.prevSeq !== null) {
      const step = frame.seq - this.prevSeq;
      if (step > this.divisor) this.seqGaps += Math.round(step / this.divisor) - 1;
    }
    if (this.prevSourceFrame !== null) {
      const step = frame.source_frame - this.prevSourceFrame;
      // Backwards is a loop or a seek, not a gap.
      if (step > this.divisor) this.frameGaps += 1;
    }
    this.prevSeq = frame.seq;
    this.prevSourceFrame = frame.source_frame;
    if (frame.t && frame.t.pub_ns) {
      const pageNs = (performance.timeOrigin + now) * 1e6;
      this.pageLatencyMs.push([now, (pageNs - frame.t.pub_ns) / 1e6]);
    }
    this.errors.add(frame, now);
    this.showCalibration(frame.chains || []);
    if (this.replay && !this.seeking) {
      $("seek").value = String(frame.source_frame - this.replay.first_frame);
    }
  }

  // A subject was added or changed state: the full chain list and every subject's state. New
  // chains are drawn from the next frame on (frames name their chains' subject).
  onSubjects(msg) {
    if (this.hello && Array.isArray(msg.chains)) this.hello.chains = msg.chains;
    this.subjects.update(msg.subjects);
    this.showSubjects();
    if (Array.isArray(msg.chains)) this.showChainAlgorithms(msg.chains);
  }

  // The picker (all, or one subject by name) and the list of subjects with their state; both
  // hidden while the stream has only the unnamed subject of an unprefixed recording.
  showSubjects() {
    const named = this.subjects.named();
    $("subjects-panel").hidden = !named;
    $("legend-legs").hidden = named;
    $("legend-subjects").hidden = !named;
    const list = named ? this.subjects.list : [];
    if (this.picked !== null && !list.some((s) => s.name === this.picked)) this.pick(null);
    const picker = $("subject-picker");
    const names = list.map((s) => s.name);
    const shown = [...picker.options].slice(1).map((o) => o.value);
    if (shown.join("\n") !== names.join("\n")) {
      picker.replaceChildren(new Option("all subjects", ""), ...names.map((n) => new Option(n || "(unnamed)", n)));
    }
    picker.selectedIndex = this.picked === null ? 0 : 1 + names.indexOf(this.picked);
    $("subject-list").replaceChildren(...list.map((s) => {
      const item = document.createElement("li");
      item.dataset.subject = s.name;
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      const state = document.createElement("span");
      state.className = "state";
      item.append(swatch, s.name || "(unnamed)", state);
      return item;
    }));
    this.showSubjectStates();
  }

  // Each subject's state, with the calibration progress of the latest frame; an absent subject's
  // rows of the error table greyed.
  showSubjectStates() {
    const chains = this.latest ? this.latest.chains : [];
    for (const row of document.querySelectorAll("#errors tbody tr")) {
      row.classList.toggle("absent", this.subjects.state(row.dataset.subject) === "absent");
    }
    for (const item of $("subject-list").children) {
      const name = item.dataset.subject;
      const state = this.subjects.state(name);
      item.dataset.state = state;
      item.firstChild.style.background = state === "absent" ? "var(--dim)" : this.subjects.colour(name);
      item.lastChild.textContent = this.subjects.describe(name, chains);
    }
  }

  pick(subject) {
    this.picked = subject;
    this.errors.filter(subject);
    this.planes.resetRange();
  }

  // Live sources calibrate from the stream: "calibrating" chains say how far the window is.
  showCalibration(chains) {
    const c = chains.find((ch) => ch.status === "calibrating" && ch.calibration);
    const bar = $("calibration-progress");
    if (c) {
      const { frames, needed } = c.calibration;
      this.calibrating = true;
      const who = c.subject ? `${c.subject} ` : "";
      setText("calibration", `${who}collecting: ${frames} of ${needed} frames with every marker visible`);
      bar.hidden = false;
      bar.max = Math.max(1, needed);
      bar.value = frames;
    } else if (chains.length) {
      setText("calibration", this.calibrating || (this.hello && this.hello.source && this.hello.source.kind === "natnet")
        ? "done (live, from the stream)" : "done (from the recording)");
      bar.hidden = true;
    }
  }

  onStats(s) {
    const lat = s.lat_us || {};
    for (const key of ["solve", "total"]) {
      const q = lat[key] || {};
      setText(`${key}-p50`, fmt1(q.p50));
      setText(`${key}-p99`, fmt1(q.p99));
      setText(`${key}-max`, fmt1(q.max));
    }
    const f = s.frames || {};
    setText("dropped-server", String(f.dropped ?? "–"));
    setText("dropped-client", String((s.client && s.client.dropped) ?? "–"));
    setText("degraded", `${f.degraded ?? "–"} / ${f.over_budget ?? "–"}`);
    setText("clients", String(s.clients ?? "–"));
    this.showOutputs(s);
  }

  // The stream's own row, then one per output legikd runs (udp, vmc, natnet, recording).
  showOutputs(s) {
    setText("ws-clients", String(s.clients ?? "–"));
    const body = $("outputs").tBodies[0];
    while (body.rows.length > 1) body.deleteRow(1);
    for (const o of s.outputs || []) {
      const row = body.insertRow();
      row.dataset.kind = o.kind;
      for (const v of [o.kind, (o.targets || []).join(", "), String(o.packets), String(o.errors)]) {
        row.insertCell().textContent = v;
      }
    }
  }

  onReplay(r) {
    this.replay = r;
    $("replay-panel").hidden = false;
    setText("source-state", r.state);
    setText("replay-state", r.state);
    setText("replay-frames", String(r.frames));
    $("play-pause").textContent = r.state === "running" ? "Pause" : "Play";
    $("seek").max = String(Math.max(0, r.frames - 1));
    if (!this.seeking && r.state !== "running") $("seek").value = String(r.frame);
    $("loop").checked = !!r.loop;
    // A number, or "max" (as fast as the server solves and publishes, no frame skipped).
    const speed = $("speed");
    const wanted = String(r.speed);
    if (![...speed.options].some((o) => o.value === wanted)) {
      speed.append(new Option(r.speed === "max" ? "max" : `${r.speed}×`, wanted));
    }
    speed.value = wanted;
  }

  onError(e) {
    setText("last-message", `server: ${e.message}`);
    // A refused switch: show the names the chains really run again.
    if (this.switching) this.conn.send({ op: "algorithms" });
    this.switching = false;
  }

  onAlgorithms(a) {
    const fill = (select, names, current) => {
      if (select.options.length !== names.length) select.replaceChildren(...names.map((n) => new Option(n, n)));
      select.value = current;
    };
    this.switching = false;
    const first = (a.chains || [])[0];
    if (!first) return;
    fill($("algorithm"), a.algorithms || [], first.algorithm);
    fill($("variant"), a.variants || [], first.variant);
    $("variant").disabled = first.model !== "thesis";
    $("algorithm-panel").hidden = false;
    this.showChainAlgorithms(a.chains);
  }

  // chains: hello's, `algorithms`' or a frame's (frames name no model: the last one named is kept
  // per subject). A named subject's chains read "A left fabrik".
  showChainAlgorithms(chains) {
    for (const c of chains) if (c.model) this.models.set(c.subject || "", c.model);
    const modelOf = (c) => this.models.get(c.subject || "") || this.models.values().next().value;
    // The tracked and cluster models have no thesis variant: only the thesis model names one.
    const text = chains.filter((c) => c.algorithm)
      .map((c) => {
        const name = c.subject ? `${c.subject} ${c.name}` : c.name;
        return modelOf(c) !== "thesis" ? `${name} ${c.algorithm}` : `${name} ${c.algorithm}/${c.variant}`;
      })
      .join(" · ");
    if (text) setText("chain-algorithms", text);
    // One model for every subject: its name; else each subject's.
    const described = new Map();
    for (const c of chains.filter((ch) => ch.model)) {
      described.set(c.subject || "", c.model === "thesis" ? `thesis (${c.variant})` : c.model);
    }
    const models = [...new Set(described.values())];
    if (models.length === 1) setText("model", models[0]);
    else if (models.length > 1) setText("model", [...described].map(([s, m]) => `${s} ${m}`).join(" · "));
  }

  // Replay sources answer {"op":"replay"}; other sources (NatNet) report their state in /health.
  pollReplay() {
    if (this.replay) {
      this.conn.send({ op: "replay" });
    } else if ($("conn-state").dataset.state === "connected") {
      fetch("/health", { cache: "no-store" }).then((r) => r.json()).then((h) => {
        const src = h.source || {};
        setText("source-state", src.state || "–");
        if (src.natnet_version) setText("natnet-version", src.natnet_version);
      }).catch(() => {});  // the server went away: the WebSocket reconnects
    }
  }

  bindControls() {
    $("play-pause").addEventListener("click", () => {
      const running = this.replay && this.replay.state === "running";
      this.conn.send({ op: running ? "pause" : "resume" });
    });
    $("speed").addEventListener("change", (e) => {
      const v = e.target.value;
      this.conn.send({ op: "speed", speed: v === "max" ? "max" : Number(v) });
    });
    $("loop").addEventListener("change", (e) => this.conn.send({ op: "loop", loop: e.target.checked }));
    const seek = $("seek");
    seek.addEventListener("pointerdown", () => { this.seeking = true; });
    seek.addEventListener("input", () => { this.seeking = true; setText("replay-frame", seek.value); });
    seek.addEventListener("change", () => {
      this.seeking = false;
      this.conn.send({ op: "seek", frame: Number(seek.value) });
    });
    $("subject-picker").addEventListener("change", (e) => {
      const i = e.target.selectedIndex;
      this.pick(i <= 0 ? null : this.subjects.list[i - 1].name);
    });
    $("apply-algorithm").addEventListener("click", () => {
      setText("last-message", "");
      this.switching = true;
      this.conn.send({ op: "set_algorithm", algorithm: $("algorithm").value, variant: $("variant").value });
    });
  }

  render(t) {
    requestAnimationFrame((next) => this.render(next));
    const chains = this.latest ? (this.latest.chains || []).filter((c) => this.subjects.shows(c, this.picked)) : null;
    this.planes.draw(chains, (name) => this.subjects.colour(name));
    this.errors.draw(t);
    if (t - this.lastText >= kTextRefreshMs) {
      this.lastText = t;
      this.refreshText(t);
    }
  }

  refreshText(now) {
    while (this.arrivals.length && this.arrivals[0] < now - 1000) this.arrivals.shift();
    while (this.pageLatencyMs.length && this.pageLatencyMs[0][0] < now - 2000) this.pageLatencyMs.shift();
    setText("recv-rate", this.latest ? `${this.arrivals.length} frames/s` : "–");
    setText("frames-received", String(this.framesReceived));
    setText("frame-gaps", String(this.frameGaps));
    setText("seq-gaps", String(this.seqGaps));
    if (this.latest) {
      setText("source-frame", String(this.latest.source_frame));
      this.showChainAlgorithms((this.latest.chains || []).map((c) => ({ ...c })));
      this.showSubjectStates();
      if (this.replay) setText("replay-frame", String(this.latest.source_frame - this.replay.first_frame));
    }
    const lat = this.pageLatencyMs.map((p) => p[1]).sort((a, b) => a - b);
    setText("page-p50", lat.length ? quantile(lat, 0.5).toFixed(2) : "–");
    setText("page-p99", lat.length ? quantile(lat, 0.99).toFixed(2) : "–");
    setText("page-max", lat.length ? lat[lat.length - 1].toFixed(2) : "–");
  }
}

window.addEventListener("DOMContentLoaded", () => new Dashboard());
