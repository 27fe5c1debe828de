// The legikd dashboard in a real browser: headless Debian chromium driven by playwright-core,
// against legikd on loopback replaying the synthetic trial, and against a scripted stream of
// several subjects (the page from legikd, its WebSocket answered by this process).
// With LEGIK (the CLI) and the shared recordings (LEGIK_TEST_DATA, default ../shared/data beside
// the checkout), also against legikd replaying two shared trials combined as subjects A and B.
// Usage: node dashboard.test.mjs LEGIKD SCRATCH_DIR [LEGIK]   (run.sh checks the prerequisites)
// Fails on any console error or page error (except the refused WebSocket connections while
// legikd restarts, which that step causes on purpose).

import { execFileSync, spawn } from "node:child_process";
import { createSocket } from "node:dgram";
import { existsSync, mkdtempSync, rmSync } from "node:fs";
import { dirname, join } from "node:path";
import { fileURLToPath } from "node:url";
import { setTimeout as sleep } from "node:timers/promises";

import { chromium } from "playwright-core";

import { Subjects, kSubjectPalette } from "../../server/web/subjects.js";

const kDeadlineMs = 80000;
const [legikdPath, scratch, legikPath] = process.argv.slice(2);
const testData = process.env.LEGIK_TEST_DATA ||
  join(dirname(fileURLToPath(import.meta.url)), "..", "..", "..", "shared", "data");
const chromiumPath = process.env.LEGIK_CHROMIUM || "/usr/bin/chromium";

let step = "start";
const children = new Set();  // legikd processes, killed whatever happens
process.on("exit", () => children.forEach((p) => p.kill("SIGKILL")));
const steps = [];
const problems = [];  // console and page errors; any fails the test at the next check
function check(ok, what) {
  if (problems.length) throw new Error(`${problems.length} browser errors:\n  ${problems.join("\n  ")}`);
  if (!ok) throw new Error(`${step}: ${what}`);
}

// A VMC receiver on loopback (the dashboard lists legikd's outputs and their packet counts).
const vmcSink = { socket: createSocket("udp4"), port: 0, packets: 0 };
vmcSink.socket.on("message", () => { vmcSink.packets += 1; });

// Starts legikd (by default on the synthetic trial with a VMC output to vmcSink); resolves with
// {proc, port} once it printed its address.
function startLegikd(listen, source = ["--synthetic", "--vmc", `127.0.0.1:${vmcSink.port}`]) {
  return new Promise((resolve, reject) => {
    const proc = spawn(legikdPath, [...source, "--listen", listen, "--log-level", "warn"],
      { stdio: ["ignore", "pipe", "pipe"] });
    children.add(proc);
    proc.on("exit", () => children.delete(proc));
    let out = "";
    let err = "";
    proc.stdout.on("data", (d) => {
      out += d;
      const m = out.match(/listening on 127\.0\.0\.1:(\d+)/);
      if (m) resolve({ proc, port: Number(m[1]) });
    });
    proc.stderr.on("data", (d) => { err += d; });
    proc.on("exit", (code) => reject(new Error(`legikd exited (${code}) before listening: ${err}`)));
  });
}

function stopLegikd(proc) {
  return new Promise((resolve) => {
    if (proc.exitCode !== null) return resolve();
    proc.on("exit", resolve);
    proc.kill("SIGTERM");
  });
}

const text = (page, sel) => page.locator(sel).innerText();
const number = async (page, sel) => Number(await text(page, sel));

async function waitText(page, sel, predicate, what, timeout = 10000) {
  const start = Date.now();
  let last = "";
  while (Date.now() - start < timeout) {
    last = await text(page, sel);
    if (predicate(last)) return last;
    await sleep(50);
  }
  throw new Error(`${step}: ${what} (${sel} is '${last}')`);
}

async function waitReplay(frames, predicate, what, timeout = 5000) {
  const start = Date.now();
  while (!(frames.replay && predicate(frames.replay))) {
    if (Date.now() - start > timeout) throw new Error(`${step}: ${what} (last replay: ${JSON.stringify(frames.replay)})`);
    await sleep(50);
  }
}

const sourceRate = (a, b) => (b.source_frame - a.source_frame) / ((b.t.pub_ns - a.t.pub_ns) / 1e9);

// The embedded files' headers, fetched by this process (outside the page).
async function assetHeaders(url) {
  const js = await fetch(`${url}dashboard.js`);
  check(js.status === 200 && js.headers.get("content-type") === "text/javascript; charset=utf-8",
    `GET /dashboard.js: ${js.status} ${js.headers.get("content-type")}`);
  check(js.headers.get("cache-control") === "no-cache", "assets are revalidated (Cache-Control: no-cache)");
  const etag = js.headers.get("etag");
  const again = await fetch(`${url}dashboard.js`, { headers: { "If-None-Match": etag } });
  check(again.status === 304, `a matching If-None-Match gets ${again.status}, not 304`);
  const css = await fetch(`${url}dashboard.css`);
  check(css.headers.get("content-type") === "text/css; charset=utf-8", "CSS content type");
  check((await fetch(`${url}..%2fCMakeLists.txt`)).status === 404, "no path outside the embedded files");
}

async function connects(page, server) {
  const url = `http://127.0.0.1:${server.port}/`;
  const response = await page.goto(url);
  check(response.status() === 200, `GET / answered ${response.status()}`);
  check(/default-src 'none'/.test(response.headers()["content-security-policy"] || ""), "GET / has the CSP");
  await assetHeaders(url);
  await waitText(page, "#conn-state", (t) => t === "connected", "the page connects");
  await waitText(page, "#frames-received", (t) => Number(t) > 20, "frames arrive");
  check((await text(page, "#source-kind")) === "synthetic", "source kind shown");
  // legikd with no flags runs the best model the markers allow: the tracked model on the
  // synthetic trial's Plug-in Gait markers, calibrated from the recording before the first frame.
  await waitText(page, "#model", (t) => t === "tracked", "the page shows the default model");
  await waitText(page, "#calibration", (t) => t.startsWith("done"), "the page shows the calibration done");
  check(await page.locator("#calibration-progress").isHidden(), "no calibration progress bar once calibrated");
  // One unnamed subject (an unprefixed recording): no subject picker, the left/right legend.
  check(await page.locator("#subjects-panel").isHidden(), "no subject picker for the unnamed subject");
  check(await page.locator("#legend-legs").isVisible(), "the left blue / right orange legend");
}

// The page's subject bookkeeping (server/web/subjects.js, no DOM) on its own: a palette's worth
// of subjects get distinct colours, the same subjects the same colours again (a reload), the
// unnamed subject none; absent and unpicked subjects are not drawn.
function subjectLogic() {
  // A..J: some of these names hash to one palette slot; the later ones move to free slots.
  const names = kSubjectPalette.map((_, i) => String.fromCharCode(65 + i));
  const list = names.map((name) => ({ name, state: "tracking", chains: ["left", "right"] }));
  const a = new Subjects();
  a.update(list);
  const colours = names.map((n) => a.colour(n));
  check(new Set(colours).size === names.length, `${names.length} subjects, colours ${JSON.stringify(colours)}`);
  const b = new Subjects();
  b.update(list);
  check(names.every((n, i) => b.colour(n) === colours[i]), "the same subjects get the same colours again");
  b.update([]);  // a hello that predates subjects
  check(b.list.length === 1 && b.list[0].name === "" && !b.named() && b.colour("") === null,
    `no subjects listed: one unnamed subject without a colour (${JSON.stringify(b.list)})`);
  a.update([{ name: "A", state: "tracking" }, { name: "B", state: "absent" }, { name: "C", state: "calibrating" }]);
  check(a.shows({ subject: "A" }, null) && !a.shows({ subject: "B" }, null) && !a.shows({ subject: "A" }, "C"),
    "shows: every present subject, or the picked one; never an absent one");
  const calibrating = [{ subject: "C", name: "left", calibration: { frames: 12, needed: 360 } }];
  check(a.describe("C", calibrating) === "calibrating: 12 of 360 frames" && a.describe("B", calibrating) === "absent",
    `describe: ${a.describe("C", calibrating)} / ${a.describe("B", calibrating)}`);
}

// A scripted legik/1 stream of several subjects: hello, frames every 25 ms, `subjects` messages
// when the test says. Each subject stands at its own lateral offset (metres, +y; +z up, facing +x).
class FakeStream {
  static kNeeded = 360;

  constructor(subjects) {
    this.subjects = subjects;  // [{name, state, y, frozen?}]
    this.seq = 0;
    this.ws = null;
    this.timer = null;
  }

  static legs(y, sway) {
    const leg = (side, dy) => ["HJC", "KNE", "ANK", "TOE"].map((j, k) => ({
      name: `${side}${j}`,
      pos: [[0, 0.02 + sway, 0, 0.15][k], y + dy, [0.9, 0.5, 0.08, 0.02][k]],
    }));
    return [["left", leg("L", 0.1)], ["right", leg("R", -0.1)]];
  }

  chainList() {
    return this.subjects.flatMap((s) => FakeStream.legs(s.y, 0).map(([name, joints]) => ({
      name, subject: s.name, model: "tracked", algorithm: "fabrik", variant: "unconstrained",
      markerset: "plug-in-gait", joints: joints.map((j) => j.name), inputs: [] })));
  }

  subjectList() {
    return this.subjects.map((s) => ({ name: s.name, state: s.state, chains: ["left", "right"], unmatched: 0 }));
  }

  // Takes the page's WebSocket (page.routeWebSocket); nothing reaches legikd.
  attach(ws) {
    this.ws = ws;
    ws.onMessage(() => {});  // subscribe, algorithms, replay: a fake answers none of them
    ws.onClose(() => { clearInterval(this.timer); this.ws = null; });
    ws.send(JSON.stringify({ op: "hello", schema: "legik/1", server: "fake", session: "fake-1",
      source: { kind: "natnet", name: "fake NatNet 4.1 @ 127.0.0.1", rate_hz: 40 }, up: "+z", units: "m",
      chains: this.chainList(), subjects: this.subjectList() }));
    this.timer = setInterval(() => this.frame(), 25);
  }

  // A subject keeps sending its last pose when `frozen` (what the page must not draw once the
  // subject is absent); a calibrating one sends markers and its progress, no solved joints.
  frame() {
    this.seq += 1;
    const sway = 0.05 * Math.sin(this.seq / 10);
    const chains = this.subjects.flatMap((s) => FakeStream.legs(s.y, s.frozen ? 0 : sway).map(([name, joints]) => {
      const calibrating = s.state === "calibrating";
      return { name, subject: s.name, algorithm: "fabrik", variant: "unconstrained",
        status: calibrating ? "calibrating" : "converged", iterations: 3, residual_m: calibrating ? null : 0.001,
        ...(calibrating ? { calibration: { frames: 40, needed: FakeStream.kNeeded } } : {}),
        joints: joints.map((j) => ({ name: j.name, pos: calibrating ? null : j.pos, measured: j.pos,
          err_m: calibrating ? null : 0.004 })) };
    }));
    const now = BigInt(Date.now()) * 1000000n;
    this.ws.send(`{"op":"frame","seq":${this.seq},"source_frame":${this.seq},"status":"ok",` +
      `"t":{"capture_ns":${now},"rx_ns":${now},"solved_ns":${now},"pub_ns":${now}},` +
      `"lat_us":{"solve":20,"total":40},"chains":${JSON.stringify(chains)}}`);
  }

  announce() {
    this.ws.send(JSON.stringify({ op: "subjects", subjects: this.subjectList(), chains: this.chainList() }));
  }
}

async function until(predicate, what, timeout = 5000) {
  const start = Date.now();
  let last;
  while (Date.now() - start < timeout) {
    last = await predicate();
    if (last && last.ok) return last;
    await sleep(50);
  }
  throw new Error(`${step}: ${what} (last: ${JSON.stringify(last)})`);
}

// The subject list as shown: name -> {state, text, colour (the swatch's rgb)}.
const subjectItems = (page) => page.$$eval("#subject-list li", (items) => Object.fromEntries(items.map((li) => [
  li.dataset.subject, { state: li.dataset.state, text: li.querySelector(".state").innerText,
    colour: getComputedStyle(li.querySelector(".swatch")).backgroundColor }])));

// How many pixels of each colour ("rgb(r, g, b)") the coronal plane has: the subjects stand side
// by side in the front view.
const colourPixels = (page, colours) => page.$eval("#plane-coronal", (canvas, wanted) => {
  const rgb = wanted.map((c) => c.match(/\d+/g).map(Number));
  const d = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data;
  const counts = rgb.map(() => 0);
  for (let p = 0; p < d.length; p += 4) {
    rgb.forEach((c, k) => { if (d[p] === c[0] && d[p + 1] === c[1] && d[p + 2] === c[2] && d[p + 3] === 255) counts[k] += 1; });
  }
  return counts;
}, colours);

const kDrawn = 40;  // pixels of a subject's colour that mean its legs are drawn

// Subjects: colours distinct per subject, the picker filters the planes and the error table, a
// subject added by a `subjects` message is drawn from the next frames, an absent one is not drawn.
async function subjectsShown(page, frames) {
  const other = await page.context().newPage();
  watchErrors(other, frames);
  const stream = new FakeStream([{ name: "A", state: "tracking", y: 0 }, { name: "B", state: "calibrating", y: 1.2 }]);
  await other.routeWebSocket(/\/stream$/, (ws) => stream.attach(ws));
  await other.goto(page.url());
  try {
    await waitText(other, "#conn-state", (t) => t === "connected", "the page takes the scripted stream");
    check(await other.locator("#subjects-panel").isVisible(), "the subject picker is shown for named subjects");
    let items = await until(async () => {
      const it = await subjectItems(other);
      return { ok: it.B && it.B.text === `calibrating: 40 of ${FakeStream.kNeeded} frames`, it };
    }, "B's calibration progress is listed");
    check(items.it.A.state === "tracking" && items.it.A.text === "tracking", `A is listed tracking (${JSON.stringify(items.it.A)})`);
    await waitText(other, "#calibration", (t) => t.startsWith("B collecting: 40 of 360"), "the calibration names the subject");
    const colours = { A: items.it.A.colour, B: items.it.B.colour };
    check(colours.A !== colours.B, `A and B have one colour (${colours.A})`);
    // B calibrating: markers only, none of its colour; then B tracking: drawn next to A.
    let px = await until(async () => { const c = await colourPixels(other, [colours.A, colours.B]); return { ok: c[0] > kDrawn, c }; },
      "A's legs are drawn in A's colour");
    check(px.c[1] === 0, `B is drawn while it calibrates (${px.c[1]} pixels of its colour)`);
    stream.subjects[1].state = "tracking";
    stream.announce();
    await until(async () => { const c = await colourPixels(other, [colours.A, colours.B]); return { ok: c[0] > kDrawn && c[1] > kDrawn, c }; },
      "A and B are drawn, each in its colour, once B tracks");
    check((await subjectItems(other)).B.text === "tracking", "B is listed tracking");

    // The picker: the planes and the error table show the picked subject only.
    const pickerNames = await other.locator("#subject-picker option").allInnerTexts();
    check(JSON.stringify(pickerNames) === JSON.stringify(["all subjects", "A", "B"]), `picker options ${JSON.stringify(pickerNames)}`);
    const errorRows = () => other.$$eval("#errors tbody tr", (rows) => rows.filter((r) => !r.hidden).map((r) => r.innerText));
    await until(async () => { const r = await errorRows(); return { ok: r.some((t) => t.startsWith("A:LKNE")) && r.some((t) => t.startsWith("B:LKNE")), r }; },
      "the error table has both subjects' joints");
    for (const [name, shown, hidden] of [["A", colours.A, colours.B], ["B", colours.B, colours.A]]) {
      await other.selectOption("#subject-picker", name);
      await until(async () => { const c = await colourPixels(other, [shown, hidden]); return { ok: c[0] > kDrawn && c[1] === 0, c }; },
        `only ${name} is drawn once picked`);
      const rows = await errorRows();
      check(rows.length > 0 && rows.every((t) => t.startsWith(`${name}:`)), `${name} picked: error rows ${JSON.stringify(rows)}`);
    }
    await other.selectOption("#subject-picker", "");
    await until(async () => { const c = await colourPixels(other, [colours.A, colours.B]); return { ok: c[0] > kDrawn && c[1] > kDrawn, c }; },
      "all subjects drawn again");

    // A third subject walks in: announced by a `subjects` message, drawn from the next frames.
    stream.subjects.push({ name: "C", state: "tracking", y: -1.2 });
    stream.announce();
    items = await until(async () => { const it = await subjectItems(other); return { ok: it.C && it.C.text === "tracking", it }; },
      "C is listed");
    colours.C = items.it.C.colour;
    check(new Set(Object.values(colours)).size === 3, `three subjects, three colours ${JSON.stringify(colours)}`);
    await until(async () => { const c = await colourPixels(other, [colours.A, colours.B, colours.C]); return { ok: c.every((n) => n > kDrawn), c }; },
      "C is drawn without a reload");
    check((await other.locator("#subject-picker option").allInnerTexts()).includes("C"), "C can be picked");

    // B leaves: the page hides it even though its frames still carry its last pose.
    stream.subjects[1].state = "absent";
    stream.subjects[1].frozen = true;
    stream.announce();
    await until(async () => { const c = await colourPixels(other, [colours.A, colours.B, colours.C]); return { ok: c[0] > kDrawn && c[1] === 0 && c[2] > kDrawn, c }; },
      "absent B is not drawn at its last pose");
    items = await subjectItems(other);
    check(items.B.state === "absent" && items.B.text === "absent", `B is listed absent (${JSON.stringify(items.B)})`);
    check(await other.$eval('#subject-list li[data-subject="B"]', (li) => Number(getComputedStyle(li).opacity) < 1), "absent B is greyed");
  } finally {
    await other.close();
  }
}

async function plotsChange(page) {
  const planes = page.locator("#planes");
  const a = await planes.screenshot();
  await sleep(400);
  const b = await planes.screenshot();
  check(!a.equals(b), "the plane plots are identical in two screenshots 0.4 s apart");
  const errA = await page.locator("#error-plot").screenshot();
  await sleep(300);
  check(!errA.equals(await page.locator("#error-plot").screenshot()), "the error plot does not move");
}

async function errorValues(page) {
  const rows = await page.locator("#errors tbody tr").allInnerTexts();
  const knee = rows.find((r) => r.startsWith("LKNE"));
  check(knee !== undefined, `no LKNE error row (rows: ${JSON.stringify(rows)})`);
  // The current error of one frame can round to 0.0 mm (a good solve); the running mean cannot.
  const mm = [...knee.matchAll(/(\d+\.\d) mm/g)].map((m) => Number(m[1]));
  check(mm.length === 2 && mm[0] >= 0 && mm[0] < 500 && mm[1] > 0 && mm[1] < 500,
    `LKNE error '${knee}' is not a plausible current / mean pair`);
  check(/\d+\.\d/.test(await text(page, "#total-p99")), "latency p99 shown (from stats)");
  check(/^\d+$/.test(await text(page, "#dropped-server")), "dropped-frame counter shown");
  if (process.env.LEGIK_DASHBOARD_SCREENSHOT) {
    await page.screenshot({ path: process.env.LEGIK_DASHBOARD_SCREENSHOT, fullPage: true });
  }
}

async function replayControls(page, frames) {
  check(await page.locator("#replay-panel").isVisible(), "replay panel visible for a replay source");
  await page.click("#play-pause");
  await waitText(page, "#replay-state", (t) => t === "paused", "pause is reported");
  await sleep(300);  // a frame already solved before the pause may still arrive
  const pausedAt = frames.count;
  await sleep(800);
  check(frames.count === pausedAt, `${frames.count - pausedAt} frames arrived while paused`);
  await page.click("#play-pause");
  await waitText(page, "#replay-state", (t) => t === "running", "play is reported");
  await sleep(500);
  check(frames.count > pausedAt + 10, "frames resume after play");
  await page.locator("#seek").fill("0");
  await sleep(300);
  const afterSeek = frames.last.source_frame;
  check(afterSeek < 1 + 120, `seek to frame 0: the stream is at source frame ${afterSeek}`);
  await page.selectOption("#speed", "2");
  await waitReplay(frames, (r) => r.speed === 2, "the server reports speed 2");
  const f0 = frames.last;
  await sleep(1000);
  // Source frames per second of the server's own clock (publish times): the page's and this
  // process's scheduling delays do not enter.
  const rate = sourceRate(f0, frames.last);
  check(rate > 160 && rate < 320, `at 2× the 120 Hz source plays ${rate.toFixed(0)} frames/s`);
  // max: no source frame is skipped, whatever this machine's load (each frame the page gets is as
  // many source frames on as it is seqs on; the synthetic trial may loop back to frame 0). The
  // rate is printed, not asserted: it is the machine's, not a guarantee.
  await page.selectOption("#speed", "max");
  await waitReplay(frames, (r) => r.speed === "max", "the server reports speed max");
  check((await page.locator("#speed").inputValue()) === "max", "the speed picker shows max");
  await sleep(200);  // frames published before the switch may still arrive
  const m0 = frames.last;
  frames.log = [];
  await sleep(1000);
  const log = frames.log;
  frames.log = null;
  const skipped = log.slice(1).filter(([seq, sf], i) => sf > log[i][1] && sf - log[i][1] !== seq - log[i][0]);
  check(log.length > 10 && skipped.length === 0,
        `at max no source frame is skipped (${log.length} frames, ${skipped.length} skips ${JSON.stringify(skipped.slice(0, 3))})`);
  const published = (frames.last.seq - m0.seq) / ((frames.last.t.pub_ns - m0.t.pub_ns) / 1e9);
  console.log(`figures: at max the server published ${published.toFixed(0)} frames/s`);
  await page.selectOption("#speed", "1");
  await waitReplay(frames, (r) => r.speed === 1, "the server reports speed 1 again");
}

// A page opened after the switch is told the new algorithm in its hello.
async function laterClientsGetTheNewHello(page, frames) {
  const other = await page.context().newPage();
  watchErrors(other, frames);
  const hello = new Promise((resolve) => other.on("websocket", (ws) => ws.on("framereceived", ({ payload }) => {
    const msg = JSON.parse(payload);
    if (msg.op === "hello") resolve(msg);
  })));
  await other.goto(page.url());
  const h = await Promise.race([hello, sleep(10000).then(() => null)]);
  await other.close();
  check(h && h.chains.every((c) => c.algorithm === "ccd"), `a new client's hello: ${JSON.stringify(h && h.chains)}`);
}

async function algorithmSwitch(page, frames) {
  check(await page.locator("#algorithm-panel").isVisible(), "algorithm panel visible");
  check(frames.last.chains[0].algorithm === "fabrik", `starts with ${frames.last.chains[0].algorithm}`);
  await page.selectOption("#algorithm", "ccd");
  await page.click("#apply-algorithm");
  const switchStart = Date.now();
  while (frames.last.chains.some((c) => c.algorithm !== "ccd") && Date.now() - switchStart < 10000) await sleep(50);
  check(frames.last.chains.every((c) => c.algorithm === "ccd"), "frames name the new algorithm");
  await waitText(page, "#chain-algorithms", (t) => t.includes("left ccd") && !t.includes("/"),
    "the page shows it (the tracked model: no variant)");
  check((await text(page, "#last-message")) === "", "no error reply");
  await laterClientsGetTheNewHello(page, frames);
  // The tracked model has no thesis variants: the picker is disabled. A switch the server
  // refuses anyway (a page that enabled it) is shown, and the chains keep their algorithm.
  check(await page.locator("#variant").isDisabled(), "the variant picker is disabled for the tracked model");
  await page.$eval("#variant", (el) => { el.disabled = false; });
  await page.selectOption("#variant", "sacrum");
  await page.click("#apply-algorithm");
  await waitText(page, "#last-message", (t) => t.includes("variants apply to the thesis model only"), "the refusal is shown");
  check(frames.last.chains.every((c) => c.algorithm === "ccd" && c.variant === "unconstrained"),
    "a refused switch changed the frames");
  const start = Date.now();
  while ((await page.locator("#variant").inputValue()) !== "unconstrained" && Date.now() - start < 5000) await sleep(50);
  check((await page.locator("#variant").inputValue()) === "unconstrained", "the variant choice returns to the one running");
  check(await page.locator("#variant").isDisabled(), "the variant picker is disabled again");
}

async function reconnects(page, server, frames) {
  const session = await text(page, "#session");
  frames.restarting = true;
  await stopLegikd(server.proc);
  await waitText(page, "#conn-state", (t) => t.startsWith("reconnecting"), "the page notices the restart");
  server = await startLegikd(`127.0.0.1:${server.port}`);
  await waitText(page, "#conn-state", (t) => t === "connected", "the page reconnects", 15000);
  frames.restarting = false;
  check((await text(page, "#session")) !== session, "a new session after the restart");
  await waitText(page, "#frames-received", (t) => Number(t) > 5, "frames after the restart");
  return server;
}

// legikd replaying two shared trials as subjects A and B (B 3 m and 1 m off, 0.5 s later; the
// docs/cli.md example): both listed and drawn, each in its colour, and the picker narrows to one.
async function twoSubjectReplay(page, frames) {
  const a = join(testData, "c3d/btk/PiG/PiG_Motion-FlatFoot-Full.c3d");
  const b = join(testData, "c3d/btk/PiG/PiG_Motion3_FF.c3d");
  if (!legikPath || !existsSync(a) || !existsSync(b)) {
    const why = !legikPath ? "no legik CLI given" : `no shared recordings in ${testData}`;
    if (process.env.LEGIK_REQUIRE_TEST_DATA === "1") throw new Error(`${step}: ${why} and LEGIK_REQUIRE_TEST_DATA=1`);
    console.log(`two-subject replay skipped: ${why}`);
    return;
  }
  const two = join(scratch, "two.c3d");
  execFileSync(legikPath, ["combine", two, a, b, "--names", "A,B", "--offset", "0,0,0,3,1,0", "--shift", "0,0.5"]);
  const server = await startLegikd("127.0.0.1:0", ["--replay", two, "--loop"]);
  const other = await page.context().newPage();
  watchErrors(other, frames);
  try {
    await other.goto(`http://127.0.0.1:${server.port}/`);
    await waitText(other, "#conn-state", (t) => t === "connected", "the page connects to the replay");
    const items = await until(async () => {
      const it = await subjectItems(other);
      return { ok: it.A && it.B && it.A.state === "tracking" && it.B.state === "tracking", it };
    }, "A and B are listed tracking", 10000);
    const colours = [items.it.A.colour, items.it.B.colour];
    check(colours[0] !== colours[1], `A and B have one colour (${colours[0]})`);
    await until(async () => { const c = await colourPixels(other, colours); return { ok: c[0] > kDrawn && c[1] > kDrawn, c }; },
      "A and B are both drawn", 10000);
    await other.selectOption("#subject-picker", "B");
    await until(async () => { const c = await colourPixels(other, colours); return { ok: c[0] === 0 && c[1] > kDrawn, c }; },
      "only B is drawn once picked");
    const rows = await other.$$eval("#errors tbody tr", (r) => r.filter((x) => !x.hidden).map((x) => x.innerText));
    check(rows.some((t) => t.startsWith("B:LKNE")) && rows.every((t) => t.startsWith("B:")), `B picked: error rows ${JSON.stringify(rows)}`);
    if (process.env.LEGIK_DASHBOARD_SCREENSHOT) {
      await other.selectOption("#subject-picker", "");
      await sleep(500);
      await other.screenshot({ path: process.env.LEGIK_DASHBOARD_SCREENSHOT.replace(/(\.png)?$/, "-subjects.png"), fullPage: true });
    }
  } finally {
    await other.close();
    await stopLegikd(server.proc);
  }
}

// Each step names itself in `step` (failures say where) and is listed when it passed.
async function run(page, firstServer, frames) {
  let server = firstServer;
  const plan = [
    ["subject logic", () => subjectLogic()],
    ["connects", () => connects(page, server)],
    ["plots change", () => plotsChange(page)],
    ["error values", () => errorValues(page)],
    ["outputs listed", () => outputsListed(page)],
    ["subjects", () => subjectsShown(page, frames)],
    ["two-subject replay", () => twoSubjectReplay(page, frames)],
    ["replay controls", () => replayControls(page, frames)],
    ["algorithm switch", () => algorithmSwitch(page, frames)],
    ["reconnects", async () => { server = await reconnects(page, server, frames); }],
  ];
  for (const [name, fn] of plan) {
    step = name;
    const t0 = Date.now();
    await fn();
    check(true, "");
    steps.push(`${name} ${((Date.now() - t0) / 1000).toFixed(1)} s`);
  }
  return server;
}

function watchErrors(page, frames) {
  page.on("console", (m) => {
    if (m.type() !== "error") return;
    if (frames.restarting && /WebSocket connection to .* failed/.test(m.text())) return;
    problems.push(`console error: ${m.text()}`);
  });
  page.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
}

// The outputs panel: the VMC output with its target and a packet count that the receiver saw.
async function outputsListed(page) {
  const row = page.locator('#outputs tr[data-kind="vmc"]');
  await row.waitFor({ timeout: 5000 });
  const cells = await row.locator("td").allInnerTexts();
  check(cells[1] === `127.0.0.1:${vmcSink.port}`, `the vmc row names its target (${JSON.stringify(cells)})`);
  const shown = Number(cells[2]);
  check(shown > 0 && vmcSink.packets > 0, `VMC packets counted on the page (${shown}) and received (${vmcSink.packets})`);
  check(shown <= vmcSink.packets + 400, `the page's count (${shown}) is not ahead of what arrived (${vmcSink.packets})`);
  check(cells[3] === "0", `no VMC send errors (${cells[3]})`);
  await sleep(1500);  // stats come once a second
  const later = Number((await row.locator("td").allInnerTexts())[2]);
  check(later > shown, `the VMC packet count moves (${shown} -> ${later})`);
}

async function main() {
  const started = Date.now();
  await new Promise((resolve) => vmcSink.socket.bind(0, "127.0.0.1", resolve));
  vmcSink.port = vmcSink.socket.address().port;
  const profile = mkdtempSync(join(scratch, "profile-"));
  let server = await startLegikd("127.0.0.1:0");
  const context = await chromium.launchPersistentContext(profile, {
    executablePath: chromiumPath,
    headless: true,
    args: ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
      "--disable-background-networking", "--disable-component-update", "--disable-sync"],
    viewport: { width: 1280, height: 1000 },
  });
  const frames = { count: 0, last: null, replay: null, restarting: false };
  try {
    const page = context.pages()[0] || await context.newPage();
    watchErrors(page, frames);
    // What the page really receives (not what it shows): the frames' own fields.
    page.on("websocket", (ws) => ws.on("framereceived", ({ payload }) => {
      const msg = JSON.parse(payload);
      if (msg.op === "replay") frames.replay = msg;
      if (msg.op !== "frame") return;
      frames.count += 1;
      if (frames.log) frames.log.push([msg.seq, msg.source_frame]);
      frames.last = msg;
    }));
    server = await run(page, server, frames);
  } finally {
    await context.close();
    await stopLegikd(server.proc);
    vmcSink.socket.close();
    rmSync(profile, { recursive: true, force: true });
  }
  check(true, "");
  console.log(`dashboard test passed in ${((Date.now() - started) / 1000).toFixed(1)} s: ${steps.join(", ")}`);
}

const deadline = setTimeout(() => {
  console.error(`FAIL: over ${kDeadlineMs / 1000} s (at step '${step}')`);
  process.exit(1);
}, kDeadlineMs);
main().then(() => { clearTimeout(deadline); process.exit(0); },
  (e) => { console.error(`FAIL: ${e.message}`); process.exit(1); });
