// The subjects of the stream (hello's and the `subjects` message's list, docs/stream-protocol.md)
// and their colours. No DOM here: the dashboard draws what this keeps.
//
// A subject's colour is fixed by its name: the name's hash picks a palette slot, and a slot
// another subject of this session already holds moves it to the next free one, so the subjects
// stay distinct (up to the palette's 10) and a name keeps its colour across reloads. The unnamed
// subject of an unprefixed recording has no colour of its own: its legs keep left blue, right
// orange.

export const kSubjectPalette = ["#1f6fd1", "#d4621b", "#1c8a3a", "#b3261e", "#7b3fbf", "#138a83",
  "#c0388f", "#7a8a00", "#8a5a2b", "#d9a400"];

// FNV-1a over the name's UTF-16 units: any stable hash does; this one is short.
function nameHash(name) {
  let h = 0x811c9dc5;
  for (let i = 0; i < name.length; ++i) {
    h ^= name.charCodeAt(i);
    h = Math.imul(h, 0x01000193) >>> 0;
  }
  return h;
}

// "A:LKNE" for a named subject's joint (the C3D label convention), "LKNE" for the unnamed one.
export const qualified = (subject, name) => (subject ? `${subject}:${name}` : name);

export class Subjects {
  constructor() {
    this.reset();
  }

  reset() {
    this.list = [];             // [{name, state, chains, unmatched}] as the server last sent it
    this.colours = new Map();   // name -> palette colour, held for the session
  }

  // hello's or a `subjects` message's list. A hello from a server that predates subjects has none:
  // one unnamed subject, tracking.
  update(list) {
    this.list = Array.isArray(list) && list.length
      ? list.map((s) => ({ name: s.name || "", state: s.state || "tracking", chains: s.chains || [],
        unmatched: s.unmatched || 0 }))
      : [{ name: "", state: "tracking", chains: [], unmatched: 0 }];
    for (const s of this.list) this.colour(s.name);
  }

  // True when there is more than the unnamed subject: the picker and the list are worth showing.
  named() {
    return this.list.some((s) => s.name !== "");
  }

  state(name) {
    const s = this.list.find((x) => x.name === name);
    return s ? s.state : "tracking";
  }

  // The subject's colour; null for the unnamed subject. A name seen only in a frame (before its
  // `subjects` message) gets its colour then.
  colour(name) {
    if (!name) return null;
    let c = this.colours.get(name);
    if (c) return c;
    const taken = new Set(this.colours.values());
    const start = nameHash(name) % kSubjectPalette.length;
    c = kSubjectPalette[start];
    for (let k = 0; k < kSubjectPalette.length; ++k) {
      const candidate = kSubjectPalette[(start + k) % kSubjectPalette.length];
      if (!taken.has(candidate)) { c = candidate; break; }
    }
    this.colours.set(name, c);
    return c;
  }

  // Whether a chain is drawn: its subject is the one picked (null = all) and is not absent.
  shows(chain, picked) {
    const subject = chain.subject || "";
    return (picked === null || subject === picked) && this.state(subject) !== "absent";
  }

  // The subject's state as the list shows it. `chains` (the latest frame's) carry the calibration
  // progress: {"frames":F,"needed":N} on a chain that is still calibrating.
  describe(name, chains) {
    const s = this.list.find((x) => x.name === name);
    if (!s) return "";
    let text = s.state;
    if (s.state === "calibrating") {
      const c = (chains || []).find((ch) => (ch.subject || "") === name && ch.calibration);
      if (c) text = `calibrating: ${c.calibration.frames} of ${c.calibration.needed} frames`;
    }
    if (s.unmatched) text += `, ${s.unmatched} unmatched label${s.unmatched === 1 ? "" : "s"}`;
    return text;
  }
}
