// Markers and solved joints of every chain on the three anatomical planes. The view is centred
// on the pelvis (midpoint of the chains' first joints) and turned to the heading of the first
// solved chain's subject (from its left minus right hip), so a walking subject stays in place and keeps
// facing right. Several subjects share the view, each in its subject's colour (right leg dashed).

const kColors = { left: "#1f6fd1", right: "#d4621b" };
const kOtherColors = ["#7b3fbf", "#138a83", "#a0307a", "#5a6b00"];
const kRightDash = [7, 4];

// How chain `i` is drawn: the unnamed subject's legs left blue, right orange (other chains from
// a small palette); a named subject's legs in `subjectColour`, the right one dashed.
function chainStyle(chain, i, subjectColour) {
  if (subjectColour) return { colour: subjectColour, dash: chain.name === "right" ? kRightDash : [] };
  return { colour: kColors[chain.name] || kOtherColors[i % kOtherColors.length], dash: [] };
}

const sub = (a, b) => [a[0] - b[0], a[1] - b[1], a[2] - b[2]];
const dot = (a, b) => a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
const cross = (a, b) => [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]];
const norm = (a) => Math.hypot(a[0], a[1], a[2]);
const scale = (a, s) => [a[0] * s, a[1] * s, a[2] * s];

export class PlaneView {
  // canvases: {sagittal, coronal, transverse}; up: "+z" or "+y" (hello's `up`).
  constructor(canvases) {
    this.canvases = canvases;
    this.setUp("+z");
  }

  setUp(up) {
    this.up = up === "+y" ? [0, 1, 0] : [0, 0, 1];
    this.forward = up === "+y" ? [0, 0, 1] : [1, 0, 0];  // until a heading is seen
    this.halfRange = 0.6;  // metres from the centre to the canvas edge; grows to fit
  }

  // The frame's chains -> points in (forward, left, up) body axes around the pelvis.
  toBody(chains) {
    const roots = chains.map((c) => c.joints[0] && c.joints[0].pos).filter(Boolean);
    if (roots.length === 0) return null;
    const centre = scale(roots.reduce((s, p) => [s[0] + p[0], s[1] + p[1], s[2] + p[2]], [0, 0, 0]), 1 / roots.length);
    const subject = chains.find((c) => c.joints[0] && c.joints[0].pos).subject || "";
    const left = chains.find((c) => c.name === "left" && (c.subject || "") === subject);
    const right = chains.find((c) => c.name === "right" && (c.subject || "") === subject);
    const lp = left && left.joints[0] && left.joints[0].pos;
    const rp = right && right.joints[0] && right.joints[0].pos;
    if (lp && rp) {
      const lateral = sub(lp, rp);
      const horizontal = sub(lateral, scale(this.up, dot(lateral, this.up)));
      if (norm(horizontal) > 1e-3) {
        const f = cross(horizontal, this.up);
        const n = norm(f);
        // Smoothed heading: a single noisy hip marker does not spin the view.
        const blended = [0.9 * this.forward[0] + 0.1 * f[0] / n, 0.9 * this.forward[1] + 0.1 * f[1] / n,
          0.9 * this.forward[2] + 0.1 * f[2] / n];
        this.forward = scale(blended, 1 / norm(blended));
      }
    }
    const lateralAxis = cross(this.up, this.forward);
    const body = (p) => {
      const d = sub(p, centre);
      return [dot(d, this.forward), dot(d, lateralAxis), dot(d, this.up)];
    };
    return chains.map((c) => ({
      name: c.name,
      subject: c.subject || "",
      solved: c.joints.map((j) => (j.pos ? body(j.pos) : null)),
      measured: c.joints.map((j) => (j.measured ? body(j.measured) : null)),
    }));
  }

  // The view grows to fit what it drew; a new selection of subjects starts from the default again.
  resetRange() {
    this.halfRange = 0.6;
  }

  // chains: the frame's chains to draw (null or [] draws the axes only); colourOf(subject): a
  // named subject's colour (null for the unnamed one).
  draw(chains, colourOf = () => null) {
    const body = chains && chains.length ? this.toBody(chains) : null;
    if (body) {
      for (const c of body) {
        for (const p of [...c.solved, ...c.measured]) {
          if (p) this.halfRange = Math.max(this.halfRange, 1.1 * Math.max(Math.abs(p[0]), Math.abs(p[1]), Math.abs(p[2])));
        }
      }
    }
    // Axes on screen: sagittal (forward → right, up), coronal viewed from the front (subject's
    // left → screen right, up), transverse from above (forward → up, subject's left → left).
    const styles = body ? body.map((c, i) => chainStyle(c, i, colourOf(c.subject))) : [];
    this.drawPlane(this.canvases.sagittal, body, styles, (p) => [p[0], p[2]], "forward →", "up ↑");
    this.drawPlane(this.canvases.coronal, body, styles, (p) => [p[1], p[2]], "left →", "up ↑");
    this.drawPlane(this.canvases.transverse, body, styles, (p) => [-p[1], p[0]], "right →", "forward ↑");
  }

  drawPlane(canvas, body, styles, project, xLabel, yLabel) {
    const g = canvas.getContext("2d");
    const w = canvas.width;
    const h = canvas.height;
    g.clearRect(0, 0, w, h);
    const s = Math.min(w, h) / 2 / this.halfRange;
    const toScreen = (p) => {
      const [x, y] = project(p);
      return [w / 2 + x * s, h / 2 - y * s];
    };
    g.strokeStyle = "#e4e4e8";
    g.lineWidth = 1;
    g.beginPath();
    g.moveTo(0, h / 2); g.lineTo(w, h / 2); g.moveTo(w / 2, 0); g.lineTo(w / 2, h);
    g.stroke();
    g.fillStyle = "#8a8a90";
    g.font = "11px system-ui, sans-serif";
    g.fillText(xLabel, w - 62, h / 2 - 4);
    g.fillText(yLabel, w / 2 + 4, 12);
    g.fillText(`${(0.25 * s).toFixed(0)} px = 25 cm`, 4, h - 6);
    if (!body) return;
    body.forEach((c, i) => {
      const { colour, dash } = styles[i];
      g.strokeStyle = colour;
      g.fillStyle = colour;
      g.lineWidth = 3;
      g.setLineDash(dash);
      g.beginPath();
      let pen = false;
      for (const p of c.solved) {
        if (!p) { pen = false; continue; }
        const [x, y] = toScreen(p);
        if (pen) g.lineTo(x, y); else g.moveTo(x, y);
        pen = true;
      }
      g.stroke();
      g.setLineDash([]);
      for (const p of c.solved) {
        if (!p) continue;
        const [x, y] = toScreen(p);
        g.beginPath(); g.arc(x, y, 3.5, 0, 2 * Math.PI); g.fill();
      }
      g.strokeStyle = "#2b2b2b";
      g.lineWidth = 1.5;
      for (const p of c.measured) {
        if (!p) continue;
        const [x, y] = toScreen(p);
        g.beginPath(); g.arc(x, y, 6, 0, 2 * Math.PI); g.stroke();
      }
    });
  }
}
