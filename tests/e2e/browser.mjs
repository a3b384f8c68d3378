// Browser end-to-end test: loads the built web app from a local server with a preset and
// autoplay in the URL fragment, waits until it is ready, checks that frames and simulated
// time advance, that no page error occurred, and takes screenshots for the pixel checks
// done by run.sh, of the whole page and of the 3D view (whose place the app publishes in
// `data-view3d` as "x,y,width,height" in CSS pixels). A scenario file (SCENARIO, named
// "robust circle") loads through the file picker (the O key) and by dropping it on the canvas;
// one too large is refused with a message. A 4 s clip is recorded through the clip form as an
// MP4 (WebCodecs' H.264) and, on a page without WebCodecs, as an animated PNG; their containers
// are read and, in a <video> element, played, as are WebMs (VP9, VP8) picked in the form
// (CLIP_SECONDS=20 records only the MP4, for its timing). Then, from a copy of the build under a
// sub-directory (SUB_URL, the directory's address), the embed example: both iframes say
// `sphere-lab:ready` and `sphere-lab:time`, one loads another preset when the host asks and
// says ready again naming it, and an embed of the 3D view alone is drawn at 320×240 and
// 800×450 (screenshots for run.sh's pixel check); the challenge's embed posts a failing
// `sphere-lab:result` when the page asks for a check as it comes, and a passing one for the
// answer ζ = I.
// Usage: node browser.mjs URL OUT_DIR SCENARIO SUB_URL
import { chromium } from "playwright-core";
import { mkdtempSync, readFileSync, writeFileSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const [url, outDir, scenarioPath, subPathUrl] = process.argv.slice(2);
const fail = (msg) => { console.error(`browser test FAILED: ${msg}`); process.exit(1); };

// Records a clip of the 3D view at 30 frames/s from 0 to `secs` s of the history (drawn frame
// by frame) through the page's buttons in the format the form offers first, typing the span's
// end into its field; saves it to `path` and reads its container:
// { bytes, frames, width, height, secs, format, name, wallSecs, appFrames }.
const recordClip = async (page, path, secs, entry = null) => {
  await page.waitForFunction((s) => Number(document.body.dataset.simTime) >= s, secs, { timeout: 120_000 });
  const centre = async (name) => (await page.evaluate((n) => document.body.dataset[n], name)).split(",").map(Number);
  if (!(await page.evaluate(() => document.body.dataset.clipRecord))) {
    const [tx, ty] = await centre("clipToggle");
    await page.mouse.click(tx, ty);
    await page.waitForFunction(() => document.body.dataset.clipRecord, null, { timeout: 10_000 });
  }
  const [ex, ey] = await centre("clipTo");
  await page.mouse.click(ex, ey);
  await page.keyboard.press("Control+A");
  await page.keyboard.type(String(secs));
  await page.keyboard.press("Enter");
  if (entry) {
    const [fx, fy] = await centre("clipFormat");
    await page.mouse.click(fx, fy);
    await page.waitForFunction((e) => document.body.dataset[e], entry, { timeout: 10_000 })
      .catch(() => fail(`the clip form's format list has no ${entry}`));
    const [wx, wy] = await centre(entry);
    await page.mouse.click(wx, wy);
  }
  const [rx, ry] = await centre("clipRecord");
  const download = page.waitForEvent("download", { timeout: 300_000 });
  const started = Date.now();
  const framesBefore = Number(await page.evaluate(() => document.body.dataset.frames));
  await page.mouse.click(rx, ry);
  const clip = await download;
  const wallSecs = (Date.now() - started) / 1000;
  const appFrames = Number(await page.evaluate(() => document.body.dataset.frames)) - framesBefore;
  await clip.saveAs(path);
  const bytes = readFileSync(path);
  return { ...readContainer(bytes), bytes: bytes.length, name: clip.suggestedFilename(), wallSecs, appFrames };
};

// The frame count, size and duration an animated PNG (its chunks), an MP4 (its boxes: tkhd's
// size, mdhd's duration, stsz's sample count, stsd's codec) or a WebM (its EBML elements: the
// Info's duration, the track's codec and size, the clusters' blocks) says it has.
const readContainer = (bytes) => {
  if (bytes.readUInt32BE(0) === 0x1a45dfa3) return readWebm(bytes);
  if (bytes.subarray(0, 8).toString("hex") === "89504e470d0a1a0a") {
    let frames = 0, width = 0, height = 0, delay = 0;
    for (let at = 8; at + 8 <= bytes.length; ) {
      const length = bytes.readUInt32BE(at), type = bytes.subarray(at + 4, at + 8).toString("latin1");
      if (type === "IHDR") { width = bytes.readUInt32BE(at + 8); height = bytes.readUInt32BE(at + 12); }
      if (type === "acTL") frames = bytes.readUInt32BE(at + 8);
      if (type === "fcTL") delay += bytes.readUInt16BE(at + 28) / bytes.readUInt16BE(at + 30);
      at += 12 + length;
    }
    return { format: "png", frames, width, height, secs: delay };
  }
  const found = {};
  const walk = (from, to) => {
    for (let at = from; at + 8 <= to; ) {
      const size = bytes.readUInt32BE(at), type = bytes.subarray(at + 4, at + 8).toString("latin1");
      if (size < 8 || at + size > to) fail(`the clip's ${type} box at ${at} has size ${size}`);
      const body = at + 8;
      if (["moov", "trak", "mdia", "minf", "stbl"].includes(type)) walk(body, at + size);
      if (type === "tkhd") found.tkhd = body;
      if (type === "mdhd") found.mdhd = body;
      if (type === "stsz") found.stsz = body;
      if (type === "stsd") found.codec = bytes.subarray(body + 12, body + 16).toString("latin1");
      at += size;
    }
  };
  if (bytes.subarray(4, 8).toString("latin1") !== "ftyp") fail("the clip is neither a PNG nor an MP4");
  walk(0, bytes.length);
  if (!found.tkhd || !found.mdhd || !found.stsz) fail(`the MP4 lacks boxes: ${JSON.stringify(found)}`);
  return {
    format: `mp4 ${found.codec}`,
    width: bytes.readUInt32BE(found.tkhd + 76) >>> 16,
    height: bytes.readUInt32BE(found.tkhd + 80) >>> 16,
    secs: bytes.readUInt32BE(found.mdhd + 16) / bytes.readUInt32BE(found.mdhd + 12),
    frames: bytes.readUInt32BE(found.stsz + 8),
  };
};

// EBML: an element's ID keeps its length marker, its size does not.
const readWebm = (bytes) => {
  const vint = (at, keepMarker) => {
    const first = bytes[at];
    const length = Math.clz32(first) - 23;
    if (length < 1 || length > 8) fail(`the WebM has a bad variable-length integer at ${at}`);
    let value = keepMarker ? first : first & (0xff >> length);
    for (let i = 1; i < length; i++) value = value * 256 + bytes[at + i];
    return [value, length];
  };
  const found = { blocks: 0 };
  const uint = (at, size) => { let v = 0; for (let i = 0; i < size; i++) v = v * 256 + bytes[at + i]; return v; };
  const walk = (from, to) => {
    for (let at = from; at < to; ) {
      const [id, idLength] = vint(at, true);
      const [size, sizeLength] = vint(at + idLength, false);
      const body = at + idLength + sizeLength;
      if (body + size > to) fail(`the WebM's element ${id.toString(16)} at ${at} overruns its parent`);
      if ([0x18538067, 0x1549a966, 0x1654ae6b, 0xae, 0xe0, 0x1f43b675].includes(id)) walk(body, body + size);
      if (id === 0x2ad7b1) found.scale = uint(body, size);
      if (id === 0x4489) found.duration = size === 8 ? bytes.readDoubleBE(body) : bytes.readFloatBE(body);
      if (id === 0x86) found.codec = bytes.subarray(body, body + size).toString("latin1");
      if (id === 0xb0) found.width = uint(body, size);
      if (id === 0xba) found.height = uint(body, size);
      if (id === 0xa3) found.blocks += 1;
      at = body + size;
    }
  };
  walk(0, bytes.length);
  return { format: `webm ${found.codec}`, width: found.width, height: found.height,
           secs: found.duration * found.scale / 1e9, frames: found.blocks };
};

// Plays the clip file at `path` in a <video> element of `page`: what the browser's own decoder
// makes of it (duration, size, frames decoded in a second of playing).
const playBack = (page, path, mime) => page.evaluate(async ([base64, mime]) => {
  const bytes = Uint8Array.from(atob(base64), (c) => c.charCodeAt(0));
  const video = document.createElement("video");
  video.muted = true;
  video.src = URL.createObjectURL(new Blob([bytes], { type: mime }));
  const loaded = await new Promise((ok) => {
    video.onloadeddata = () => ok(true);
    video.onerror = () => ok(false);
    setTimeout(() => ok(false), 10_000);
  });
  if (!loaded) return { error: String(video.error?.message ?? "it did not load") };
  await video.play();
  await new Promise((ok) => setTimeout(ok, 1000));
  const played = { duration: video.duration, width: video.videoWidth, height: video.videoHeight,
                   frames: video.getVideoPlaybackQuality().totalVideoFrames, time: video.currentTime };
  video.remove();
  return played;
}, [readFileSync(path).toString("base64"), mime]);

const userDataDir = mkdtempSync(join(tmpdir(), "sphere-lab-chromium-"));
const browser = await chromium.launchPersistentContext(userDataDir, {
  executablePath: "/usr/bin/chromium",
  headless: true,
  viewport: { width: 1280, height: 800 },
  args: ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync"],
});
const errors = [];
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  page.on("pageerror", (e) => errors.push(`pageerror: ${e.message}`));
  page.on("console", (m) => { if (m.type() === "error") errors.push(`console: ${m.text()}`); });
  page.on("response", (r) => { if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`); });
  // The start-up is timed on an idle machine: the browser's own start (a fresh profile) is
  // over before the page loads (on two cores it slows the page's first frame by 0.2–0.4 s).
  await page.goto("about:blank");
  await page.waitForTimeout(2000);
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.firstFrameMs || document.body.dataset.error, null, { timeout: 90_000 });
  const read = () => page.evaluate(() => ({ ...document.body.dataset }));
  const a = await read();
  if (a.error) fail(`the app reports an error: ${a.error}`);
  // Each start-up phase's end, in ms since navigation (web/index.html says what each is).
  const phases = [["module downloaded", a.wasmDownloadMs], ["compiled and instantiated", a.wasmInstantiatedMs],
    ["eframe started", a.runnerStartMs], ["graphics ready", a.graphicsReadyMs], ["app created", a.appCreatedMs],
    ["first frame laid out", a.firstUiMs], ["first frame painted", a.firstFrameMs]];
  const times = phases.map(([, ms]) => Number(ms));
  if (!times.every((t, i) => t > 0 && (i === 0 || t >= times[i - 1]))) {
    fail(`start-up phases missing or out of order: ${JSON.stringify(phases)}`);
  }
  console.log(`start-up (ms since navigation; the module streams, compiling while it downloads): ${phases.map(([what, ms]) => `${what} ${ms}`).join(", ")}`);
  if (a.preset !== "fig4-7-corrected") fail(`preset from the URL not loaded: ${a.preset}`);
  if (!(a.adapter ?? "").startsWith("Gl")) fail(`without a GPU the app should run on WebGL2: ${a.adapter}`);
  const [x, y, width, height] = (a.view3d ?? "").split(",").map(Number);
  if (!(width >= 50 && height >= 50)) fail(`no 3D view on the page: data-view3d = "${a.view3d}"`);
  const view3d = { x, y, width, height };
  await page.screenshot({ path: join(outDir, "web-1.png") });
  await page.screenshot({ path: join(outDir, "web3d-1.png"), clip: view3d });
  await page.waitForTimeout(3000);
  const b = await read();
  await page.screenshot({ path: join(outDir, "web-2.png") });
  await page.screenshot({ path: join(outDir, "web3d-2.png"), clip: view3d });
  const frames = [Number(a.frames), Number(b.frames)];
  const simTime = [Number(a.simTime), Number(b.simTime)];
  if (!(frames[1] > frames[0])) fail(`frames do not advance: ${frames}`);
  if (!(simTime[1] > simTime[0])) fail(`simulated time does not advance: ${simTime}`);
  if (b.playing !== "1") fail("not playing although the link asked for autoplay");
  if (errors.length) fail(errors.join("\n"));
  // Open a scenario file with the picker, then drop one on the canvas.
  const scenario = JSON.parse(readFileSync(scenarioPath, "utf8"));
  // Once in many runs the first press gets no picker (a key reaching the page before its
  // canvas has the focus?): a second press is allowed and said.
  const pick = async (name, text) => {
    for (let press = 1; ; press++) {
      const chooser = page.waitForEvent("filechooser", { timeout: 10_000 });
      await page.mouse.move(900, 500);
      await page.keyboard.press("o");
      try {
        await (await chooser).setFiles({ name, mimeType: "application/json", buffer: Buffer.from(text) });
        return;
      } catch (e) {
        if (press === 2) throw e;
        console.log(`the O key opened no file picker for ${name}; pressing it again`);
      }
    }
  };
  await pick("picked.json", JSON.stringify({ ...scenario, name: "picked in the browser" }));
  await page.waitForFunction(() => document.body.dataset.scenario === "picked in the browser", null, { timeout: 10_000 })
    .catch(() => fail("the scenario chosen in the file picker did not load"));
  await pick("huge.json", " ".repeat(300 * 1024));
  await page.waitForFunction(() => (document.body.dataset.error ?? "").includes("huge.json is more than"), null, { timeout: 10_000 })
    .catch(async () => fail(`a huge file was not refused: ${(await read()).error}`));
  await page.evaluate((text) => {
    const data = new DataTransfer();
    data.items.add(new File([text], "dropped.json", { type: "application/json" }));
    document.getElementById("sphere_lab_canvas").dispatchEvent(new DragEvent("drop", { dataTransfer: data, bubbles: true, cancelable: true }));
  }, JSON.stringify({ ...scenario, name: "dropped in the browser" }));
  await page.waitForFunction(() => document.body.dataset.scenario === "dropped in the browser", null, { timeout: 10_000 })
    .catch(() => fail("the scenario dropped on the canvas did not load"));
  if (errors.length) fail(errors.join("\n"));
  // A clip of the 3D view at 30 frames/s, recorded from the history frame by frame and
  // downloaded: where WebCodecs offers H.264 (this Chromium does) an MP4 of the 3D view's
  // frames; then, on a page where the browser offers no video encoder, the form says so and
  // the same frames come as an animated PNG, at least ten times larger.
  const clipSecs = Number(process.env.CLIP_SECONDS ?? 4);
  const checkClip = (clip, format) => {
    const frames = Math.round(clipSecs * 30);
    if (clip.format !== format) fail(`the clip is ${clip.format}, not ${format}`);
    if (clip.frames !== frames || Math.abs(clip.secs - clipSecs) > 1e-9 * frames) {
      fail(`the ${format} clip has ${clip.frames} frames over ${clip.secs} s, not ${frames} over ${clipSecs} s`);
    }
    if (!(clip.width > 200 && clip.height > 150)) fail(`the clip is ${clip.width}×${clip.height}`);
    console.log(`browser clip: ${clip.name}, ${clip.format}, ${clip.bytes} bytes, ${clip.frames} frames of ${clip.width}×${clip.height} over ${clip.secs.toFixed(3)} s, recorded and encoded in ${clip.wallSecs.toFixed(1)} s (${clip.appFrames} frames of the app)`);
  };
  // A page opened afresh in `b` at `link` (after `init`, a script run before the page's own),
  // once its first frames are drawn: its markers. (The app asks WebCodecs which encoders it
  // has as it starts; the answer takes milliseconds.)
  const openFresh = async (b, link, what, init = null) => {
    const p = await b.newPage({ viewport: { width: 1280, height: 800 } });
    p.on("pageerror", (e) => errors.push(`${what} pageerror: ${e.message}`));
    if (init) await p.addInitScript(init);
    await p.goto(link);
    await p.waitForFunction(() => document.body.dataset.ready === "1" || document.body.dataset.error, null, { timeout: 60_000 });
    await p.waitForTimeout(3000);
    return { p, d: await p.evaluate(() => ({ ...document.body.dataset })) };
  };
  // Each clip is recorded on a page of its own at the test's link, so all have the same layout.
  const withCodecs = await openFresh(browser, url, "WebCodecs");
  const offered = withCodecs.d.clipFormats;
  if (!offered.startsWith("MP4 (H.264)")) fail(`this Chromium's WebCodecs should offer H.264: the app says "${offered}"`);
  const video = await recordClip(withCodecs.p, join(outDir, "clip.mp4"), clipSecs);
  checkClip(video, "mp4 avc1");
  // The browser plays what it recorded: the MP4, and WebMs (VP9, VP8) picked in the form.
  const plays = async (clip, path, mime) => {
    const played = await playBack(withCodecs.p, path, mime);
    if (played.error || Math.abs(played.duration - clip.secs) > 0.05 || played.width !== clip.width
        || played.height !== clip.height || !(played.frames > 0 && played.time > 0)) {
      fail(`the browser does not play its ${clip.format} clip: ${JSON.stringify(played)}`);
    }
    return `${played.frames} frames decoded in its first second`;
  };
  const mp4Played = await plays(video, join(outDir, "clip.mp4"), "video/mp4");
  if (!process.env.CLIP_SECONDS) {
    const vp9 = await recordClip(withCodecs.p, join(outDir, "clip-vp9.webm"), clipSecs, "clipVp9");
    checkClip(vp9, "webm V_VP9");
    const vp9Played = await plays(vp9, join(outDir, "clip-vp9.webm"), "video/webm");
    const vp8 = await recordClip(withCodecs.p, join(outDir, "clip-vp8.webm"), clipSecs, "clipVp8");
    checkClip(vp8, "webm V_VP8");
    const vp8Played = await plays(vp8, join(outDir, "clip-vp8.webm"), "video/webm");
    console.log(`all play in a <video> element: the MP4 (${mp4Played}), the VP9 WebM (${vp9Played}), the VP8 WebM (${vp8Played})`);
  }
  await withCodecs.p.close();
  if (errors.length) fail(errors.join("\n"));
  if (process.env.CLIP_SECONDS) { await browser.close(); process.exit(0); }
  {
    const { p: noCodecs, d } = await openFresh(browser, url, "no WebCodecs", () => { delete globalThis.VideoEncoder; });
    const says = d.clipFormats;
    if (says !== "animated PNG") fail(`without WebCodecs the form offers "${says}"`);
    const png = await recordClip(noCodecs, join(outDir, "clip.png"), clipSecs);
    checkClip(png, "png");
    if (png.width - png.width % 2 !== video.width || png.height - png.height % 2 !== video.height) {
      fail(`the PNG's frames (${png.width}×${png.height}) are not the video's (${video.width}×${video.height})`);
    }
    if (!(video.bytes * 10 <= png.bytes)) fail(`the MP4 (${video.bytes} bytes) is over a tenth of the PNG (${png.bytes})`);
    console.log(`without WebCodecs the form offers "${says}"; the MP4 is 1/${(png.bytes / video.bytes).toFixed(0)} of the PNG`);
    await noCodecs.close();
  }
  if (errors.length) fail(errors.join("\n"));
  // The benchmark sweeps (20 × 20 runs of 20 s, RBF off and on) in Web Workers: each must run
  // in workers and give the CSV that run.sh compares with the native sweep of the same spec.
  // The first runs with the page at rest (its time is the figure to report); during the second
  // the page plays the preset in the Live tab, whose frame rate and pace are reported beside
  // the same page's with no job (below). Times and rates are reported, not asserted.
  let duringSweep = "";
  for (const [which, label, play] of [["bench", "RBF off", false], ["bench-rbf", "RBF on", true]]) {
    await page.goto(url.replace(/#.*$/, `#preset=fig4-7-corrected${play ? "&play=1" : ""}&sweep=${which}`));
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.job === "sweep", null, { timeout: 60_000 });
    if (play) {
      const [lx, ly] = (await read()).liveTab.split(",").map(Number);
      await page.mouse.click(lx, ly);
      await page.waitForTimeout(1000);
      const sample = () => page.evaluate(() => ({ now: performance.now(), ...document.body.dataset }));
      const [p, q] = [await sample(), await page.waitForTimeout(4000).then(sample)];
      if (q.job !== "sweep") fail("the sweep ended before the frame rate during it was measured");
      const secs = (q.now - p.now) / 1000;
      duringSweep = `${((q.frames - p.frames) / secs).toFixed(1)} frames/s, ${((q.simTime - p.simTime) / secs).toFixed(2)}× real time`;
    }
    await page.waitForFunction(() => document.body.dataset.lastJob, null, { timeout: 400_000 });
    const done = await read();
    const [kind, jobSecs, rate, , workers] = done.lastJob.split(",");
    if (kind !== "sweep" || !(Number(workers) >= 1)) fail(`the sweep did not run in Web Workers: ${done.lastJob}; notices: ${done.notices}`);
    if (!done.sweepCsv || !done.sweepSpec) fail("the finished sweep published no CSV");
    writeFileSync(join(outDir, `sweep-${which}.csv`), done.sweepCsv);
    writeFileSync(join(outDir, `sweep-${which}.json`), done.sweepSpec);
    if (errors.length) fail(errors.join("\n"));
    console.log(`web sweep (20×20 × 20 s, ${label}) in ${workers} Web Worker(s), the page ${play ? "playing the Live tab" : "at rest"}: ${jobSecs} s, ${(Number(rate) / 1e6).toFixed(2)} M steps/s`);
  }
  // Frame rate and pace while playing at 1280×800 (SwiftShader here): Sphere Lab as it starts
  // (lean on a software renderer), drawn full, and eframe + wgpu alone drawing one label
  // (`floor=1`) in either look. Reported, not asserted.
  const rate = async (fragment) => {
    await page.goto(url.replace(/#.*$/, `#${fragment}`));
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60_000 });
    await page.waitForTimeout(1500);
    const sample = () => page.evaluate(() => ({ now: performance.now(), ...document.body.dataset }));
    const [p, q] = [await sample(), await page.waitForTimeout(4000).then(sample)];
    const secs = (q.now - p.now) / 1000;
    return { fps: (q.frames - p.frames) / secs, pace: (q.simTime - p.simTime) / secs, lean: q.lean === "1" };
  };
  const rates = [];
  for (const [label, fragment] of [
    ["Sphere Lab as it starts", "preset=fig4-7-corrected&play=1"],
    ["Sphere Lab", "preset=fig4-7-corrected&play=1&rendering=full"],
    ["floor (eframe + wgpu, one label)", "preset=fig4-7-corrected&floor=1&rendering=lean"],
    ["floor", "preset=fig4-7-corrected&floor=1&rendering=full"],
  ]) {
    const r = await rate(fragment);
    rates.push(`${label} (${r.lean ? "lean" : "full"}): ${r.fps.toFixed(1)} frames/s${fragment.includes("play=1") ? `, ${r.pace.toFixed(2)}× real time` : ""}`);
  }
  if (errors.length) fail(errors.join("\n"));
  console.log(`frame rates at 1280×800 while playing: ${rates.join("; ")}`);
  console.log(`the Live tab playing while the RBF-on sweep runs in Web Workers: ${duringSweep} (with no job: the first figure above)`);
  // A phone (390×844, touch) and a tablet (768×1024): the 3D view is drawn (run.sh checks the
  // screenshots); on the phone the panel is a drawer that a tap opens.
  const touch = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--no-first-run"] });
  try {
    for (const [w, h, name] of [[390, 844, "phone"], [768, 1024, "tablet"]]) {
      const context = await touch.newContext({ viewport: { width: w, height: h }, hasTouch: true, isMobile: true });
      const small = await context.newPage();
      small.on("pageerror", (e) => errors.push(`${name} pageerror: ${e.message}`));
      await small.goto(url.replace(/#.*$/, "#preset=fig4-7-corrected&play=1"));
      await small.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60_000 });
      await small.waitForTimeout(2000);
      const d = await small.evaluate(() => ({ ...document.body.dataset }));
      const [vx, vy, vw, vh] = (d.view3d ?? "").split(",").map(Number);
      if (!(vw >= 100 && vh >= 100)) fail(`${name}: no 3D view: data-view3d = "${d.view3d}"`);
      await small.screenshot({ path: join(outDir, `${name}-3d.png`), clip: { x: vx, y: vy, width: vw, height: vh } });
      if (name === "phone") {
        if (d.drawer !== "closed") fail(`phone: the drawer is "${d.drawer}", not closed`);
        const [bx, by] = d.drawerToggle.split(",").map(Number);
        await small.touchscreen.tap(bx, by);
        await small.waitForFunction(() => document.body.dataset.drawer === "open", null, { timeout: 10_000 })
          .catch(() => fail("phone: tapping the drawer button did not open the panel"));
        await small.screenshot({ path: join(outDir, "phone-drawer.png") });
      } else if (d.drawer !== "") fail(`tablet: the drawer is "${d.drawer}", not the side panel`);
      console.log(`${name} ${w}×${h}: 3D view ${vw}×${vh}${name === "phone" ? ", the drawer opens on a tap" : ", side panel"}`);
      await context.close();
    }
  } finally {
    await touch.close();
  }
  if (errors.length) fail(errors.join("\n"));
  // Saved state: while it draws, eframe saves the app's state to localStorage every 30 s (the
  // web build has no eframe persistence feature, so this is eframe's plain string store); a
  // page then opened with no link starts from it. The first page leaves so as not to save over it.
  {
    await page.goto("about:blank");
    const base = url.replace(/#.*$/, "");
    const { p } = await openFresh(browser, `${base}#preset=fig8-9-corrected&play=1`, "saved state");
    await p.waitForFunction(() => (localStorage.getItem("sphere-lab/state") ?? "").includes('"preset":"fig8-9-corrected"'),
      null, { timeout: 60_000 }).catch(() => fail("saved state: nothing saved to localStorage within 60 s"));
    await p.close();
    const { p: again, d } = await openFresh(browser, base, "saved state reopened");
    if (d.preset !== "fig8-9-corrected") fail(`saved state: a page opened with no link has preset "${d.preset}"`);
    console.log(`saved state: saved to localStorage while playing, and a page opened with no link starts from it (${d.preset})`);
    await again.close();
  }
  // Without a GPU, a link asking for WebGPU gets WebGL2 and says so.
  {
    const { p, d } = await openFresh(browser, `${url}&backend=webgpu`, "backend=webgpu without WebGPU");
    if (!(d.adapter ?? "").startsWith("Gl")) fail(`backend=webgpu without WebGPU: the app runs on "${d.adapter}"`);
    if (!(d.notices ?? "").includes("backend = webgpu is not available here")) {
      fail(`backend=webgpu without WebGPU: no notice says so: "${d.notices}"`);
    }
    console.log(`backend=webgpu without WebGPU: ${d.adapter}, told: ${d.notices.split("\n").find((n) => n.includes("backend"))}`);
    await p.close();
  }
  // WebGPU (SwiftShader's Vulkan behind Chromium's WebGPU, which these flags switch on): the
  // app must pick it over WebGL2 by itself and with backend=webgpu, and take WebGL2 with
  // backend=webgl; each lays out the 3D view and keeps drawing frames without errors. The
  // WebGPU pixels are not checked: headless screenshots of this configuration come out blank
  // (the page background too), and egui's own capture never completes there.
  const webgpu = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
    args: ["--no-sandbox", "--enable-unsafe-webgpu", "--use-webgpu-adapter=swiftshader", "--enable-features=Vulkan", "--no-first-run"] });
  try {
    for (const [part, wanted] of [["", "BrowserWebGpu"], ["&backend=webgpu", "BrowserWebGpu"], ["&backend=webgl", "Gl"]]) {
      const what = `WebGPU offered${part ? `, ${part.slice(1)}` : ""}`;
      const { p, d: g } = await openFresh(webgpu, `${url}${part}`, what);
      if (g.error) fail(`${what}: the app reports an error: ${g.error}`);
      if (!(g.adapter ?? "").startsWith(wanted)) fail(`${what}: the app runs on "${g.adapter}", not ${wanted}`);
      if ((g.notices ?? "").includes("backend")) fail(`${what}: ${g.notices}`);
      const [, , gw, gh] = (g.view3d ?? "").split(",").map(Number);
      if (!(gw >= 50 && gh >= 50)) fail(`${what}: no 3D view: data-view3d = "${g.view3d}"`);
      await p.waitForTimeout(2000);
      const g2 = await p.evaluate(() => ({ ...document.body.dataset }));
      if (!(Number(g2.frames) > Number(g.frames) && Number(g2.simTime) > Number(g.simTime))) {
        fail(`${what}: frames ${g.frames} → ${g2.frames}, simulated time ${g.simTime} → ${g2.simTime}`);
      }
      console.log(`${what}: ${g.adapter}, ${g.lean === "1" ? "lean" : "full"} drawing, 3D view ${gw}×${gh}, ${((g2.frames - g.frames) / 2).toFixed(1)} frames/s`);
      await p.close();
    }
  } finally {
    await webgpu.close();
  }
  if (errors.length) fail(errors.join("\n"));
  // The embed example, from the build served under a sub-directory.
  await page.goto(`${subPathUrl}embed-example.html`);
  const messages = (id, type) => page.evaluate(([id, type]) =>
    window.sphereLabMessages[id].filter((m) => m.type === type), [id, type]);
  const waitFor = async (what, test) => {
    for (let i = 0; i < 900; i++) {
      if (await test()) return;
      await page.waitForTimeout(100);
    }
    fail(`embed: ${what}`);
  };
  for (const id of ["printed", "corrected"]) {
    await waitFor(`no sphere-lab:ready from ${id}`, async () => (await messages(id, "sphere-lab:ready")).length > 0);
    await waitFor(`no sphere-lab:time from ${id}`, async () => (await messages(id, "sphere-lab:time")).length > 1);
  }
  const ready = await messages("printed", "sphere-lab:ready");
  if (ready[0].preset !== "fig4-7-printed") fail(`embed: ready names ${JSON.stringify(ready[0])}`);
  await page.evaluate(() => send("printed", { type: "sphere-lab:load", fragment: "preset=fig10-11-smc-corrected&play=1" }));
  await waitFor("no new ready after sphere-lab:load", async () =>
    (await messages("printed", "sphere-lab:ready")).some((m) => m.preset === "fig10-11-smc-corrected"));
  // Twenty alternating loads of a diverging and a working run: every error and result the
  // host receives after a load's ready is that load's, and the diverging ones do report.
  {
    const loads = ["preset=fig4-7-printed&play=1&t=1.9", "preset=robust-circle&play=1"];
    for (let i = 0; i < 20; i++) {
      const before = (await messages("printed", "sphere-lab:ready")).length;
      await page.evaluate((fragment) => send("printed", { type: "sphere-lab:load", fragment }), loads[i % 2]);
      await waitFor(`load ${i}: no ready`, async () => (await messages("printed", "sphere-lab:ready")).length > before);
      await page.waitForTimeout(200 + 150 * (i % 5));
    }
    await page.waitForTimeout(3000);
    const all = await page.evaluate(() => window.sphereLabMessages.printed);
    let preset = null;
    let diverged = 0;
    for (const m of all) {
      if (m.type === "sphere-lab:ready") preset = m.preset;
      if ((m.type === "sphere-lab:error" || m.type === "sphere-lab:result") && preset === "robust-circle") {
        fail(`embed: after robust-circle's ready the host received ${JSON.stringify(m)}`);
      }
      if (m.type === "sphere-lab:error" && preset === "fig4-7-printed") diverged++;
    }
    if (diverged < 5) fail(`embed: only ${diverged} of the 10 printed loads reported their divergence`);
    console.log(`embed: 20 alternating loads, ${diverged} divergences reported, none after a working run's ready`);
  }
  await page.evaluate(() => send("corrected", { type: "sphere-lab:load", fragment: "embed=1&preset=fig4-7-corrected&show=3d&play=1" }));
  await waitFor("the 3D-only embed did not load", async () =>
    (await messages("corrected", "sphere-lab:ready")).length > 1);
  for (const [w, h] of [[320, 240], [800, 450]]) {
    await page.evaluate(([w, h]) => {
      const f = document.getElementById("corrected");
      f.style.width = `${w}px`; f.style.height = `${h}px`;
    }, [w, h]);
    await waitFor(`no sphere-lab:size ${w}×${h}`, async () =>
      (await messages("corrected", "sphere-lab:size")).some((m) => Math.round(m.width) === w && Math.round(m.height) === h));
    await page.waitForTimeout(1500);
    await page.locator("#corrected").screenshot({ path: join(outDir, `embed-${w}.png`) });
  }
  // The challenge: a check as it comes fails, one of the answer ζ = I (the failing result's
  // scenario, changed and sent back as the answer so far) passes.
  await waitFor("no sphere-lab:ready from the challenge", async () => (await messages("challenge", "sphere-lab:ready")).length > 0);
  await page.evaluate(() => send("challenge", { type: "sphere-lab:check" }));
  await waitFor("no sphere-lab:result after sphere-lab:check", async () => (await messages("challenge", "sphere-lab:result")).length > 0);
  const [failed] = await messages("challenge", "sphere-lab:result");
  if (failed.passed !== false) fail(`challenge: the printed ζ passed: ${JSON.stringify(failed.metrics)}`);
  await page.evaluate((scenario) => {
    scenario.controller.smc.zeta.choice = "identity";
    const b64 = (text) => btoa(String.fromCharCode(...new TextEncoder().encode(text)))
      .replaceAll("+", "-").replaceAll("/", "_").replace(/=+$/, "");
    send("challenge", { type: "sphere-lab:load", fragment: `embed=1&challenge=fix-zeta&scenario=${b64(JSON.stringify(scenario))}` });
    send("challenge", { type: "sphere-lab:check" });
  }, failed.scenario);
  await waitFor("no second sphere-lab:result", async () => (await messages("challenge", "sphere-lab:result")).length > 1);
  const passed = (await messages("challenge", "sphere-lab:result"))[1];
  if (passed.passed !== true || passed.challenge !== failed.challenge) fail(`challenge: ζ = I did not pass: ${JSON.stringify(passed.metrics)}`);
  if (errors.length) fail(errors.join("\n"));
  console.log(`embed example passed: ready, time, load and size messages; ${(await messages("printed", "sphere-lab:time")).length} time messages from one frame; the challenge's check failed as it came (rms_error ${failed.metrics.rms_error}) and passed with ζ = I (rms_error ${passed.metrics.rms_error.toFixed(3)} m)`);
  console.log(`browser test passed: first frame painted ${a.firstFrameMs} ms after navigation, frames ${frames[0]} → ${frames[1]}, simTime ${simTime[0]} → ${simTime[1]} s, 3D view ${width}×${height} at (${x}, ${y})`);
} finally {
  await browser.close();
}
