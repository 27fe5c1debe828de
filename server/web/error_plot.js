// Per-joint error (|solved − measured|, from each frame's err_m) over the last seconds: one
// line per joint, and a table with the current value and the window's mean, in millimetres.
// A named subject's joints are named "A:LKNE"; a filter shows one subject's only.

import { qualified } from "./subjects.js";

const kPalette = ["#1f6fd1", "#d4621b", "#1c8a3a", "#b3261e", "#7b3fbf", "#138a83", "#a0307a",
  "#5a6b00", "#444", "#c28f00", "#0b4f8a", "#8a4b0b"];

export class ErrorPlot {
  constructor(canvas, tbody, windowSeconds) {
    this.canvas = canvas;
    this.tbody = tbody;
    this.windowMs = windowSeconds * 1000;
    this.reset();
  }

  reset() {
    this.series = new Map();  // qualified joint name -> {subject, colour, t: [], mm: [], row}
    this.picked = null;       // the subject shown (null: every subject)
    this.tbody.replaceChildren();
  }

  // Shows `subject`'s joints only (null: every subject's). The others keep collecting.
  filter(subject) {
    this.picked = subject;
    for (const s of this.series.values()) s.row.hidden = !this.visible(s);
  }

  visible(s) {
    return this.picked === null || s.subject === this.picked;
  }

  // Adds a frame's errors at time `now` (ms, performance.now()).
  add(frame, now) {
    for (const chain of frame.chains || []) {
      for (const j of chain.joints || []) {
        if (typeof j.err_m !== "number") continue;
        this.seriesFor(chain.subject || "", j.name).push(now, j.err_m * 1000);
      }
    }
  }

  seriesFor(subject, joint) {
    const name = qualified(subject, joint);
    let s = this.series.get(name);
    if (!s) {
      const colour = kPalette[this.series.size % kPalette.length];
      const row = document.createElement("tr");
      const label = document.createElement("th");
      const swatch = document.createElement("span");
      swatch.className = "swatch";
      swatch.style.background = colour;
      label.append(swatch, name);
      const current = document.createElement("td");
      const mean = document.createElement("td");
      row.append(label, current, mean);
      row.dataset.subject = subject;
      this.tbody.append(row);
      s = { subject, colour, t: [], mm: [], row, current, mean,
        push(t, mm) { this.t.push(t); this.mm.push(mm); } };
      row.hidden = !this.visible(s);
      this.series.set(name, s);
    }
    return s;
  }

  draw(now) {
    const g = this.canvas.getContext("2d");
    const w = this.canvas.width;
    const h = this.canvas.height;
    const left = 42;
    const bottom = 18;
    g.clearRect(0, 0, w, h);
    let top = 5;  // mm, at least
    for (const s of this.series.values()) {
      let k = 0;
      while (k < s.t.length && s.t[k] < now - this.windowMs) ++k;
      if (k > 0) { s.t.splice(0, k); s.mm.splice(0, k); }
      if (this.visible(s)) for (const v of s.mm) top = Math.max(top, v);
    }
    top = Math.ceil(top / 5) * 5;
    const x = (t) => left + (w - left - 4) * (1 - (now - t) / this.windowMs);
    const y = (mm) => (h - bottom) - (h - bottom - 6) * (mm / top);
    g.strokeStyle = "#e4e4e8";
    g.fillStyle = "#8a8a90";
    g.font = "11px system-ui, sans-serif";
    g.lineWidth = 1;
    for (let i = 0; i <= 4; ++i) {
      const mm = (top * i) / 4;
      g.beginPath(); g.moveTo(left, y(mm)); g.lineTo(w, y(mm)); g.stroke();
      g.fillText(`${mm.toFixed(mm < 10 ? 1 : 0)} mm`, 2, y(mm) + 4);
    }
    for (let sec = 0; sec <= this.windowMs / 1000; sec += 2) {
      g.fillText(`−${sec} s`, x(now - sec * 1000) - 12, h - 4);
    }
    for (const s of this.series.values()) {
      if (!this.visible(s)) continue;
      g.strokeStyle = s.colour;
      g.lineWidth = 1.5;
      g.beginPath();
      s.t.forEach((t, i) => (i === 0 ? g.moveTo(x(t), y(s.mm[i])) : g.lineTo(x(t), y(s.mm[i]))));
      g.stroke();
      const n = s.mm.length;
      s.current.textContent = n ? `${s.mm[n - 1].toFixed(1)} mm` : "–";
      s.mean.textContent = n ? `${(s.mm.reduce((a, b) => a + b, 0) / n).toFixed(1)} mm` : "–";
    }
  }
}
