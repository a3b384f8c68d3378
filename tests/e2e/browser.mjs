// Browser end-to-end test: loads the built web app from a local server with a preset and
// autoplay in the URL fragment, waits until it is ready, checks that frames and simulated
// time advance, that no page error occurred, and takes screenshots for the pixel checks
// done by run.sh, of the whole page and of the 3D view (whose place the app publishes in
// `data-view3d` as "x,y,width,height" in CSS pixels). Usage: node browser.mjs URL OUT_DIR
import { chromium } from "playwright-core";
import { mkdtempSync } from "node:fs";
import { tmpdir } from "node:os";
import { join } from "node:path";

const [url, outDir] = process.argv.slice(2);
const fail = (msg) => { console.error(`browser test FAILED: ${msg}`); process.exit(1); };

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
  const started = Date.now();
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.ready === "1" || document.body.dataset.error, null, { timeout: 90_000 });
  const firstFrameMs = Date.now() - started;
  const read = () => page.evaluate(() => ({ ...document.body.dataset }));
  const a = await read();
  if (a.error) fail(`the app reports an error: ${a.error}`);
  if (a.preset !== "fig4-7-corrected") fail(`preset from the URL not loaded: ${a.preset}`);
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
  // The benchmark sweeps (20 × 20 runs of 20 s, RBF off and on), sliced across frames: each
  // must finish with the page drawing meanwhile; time and frame rate are reported, not asserted.
  for (const [which, label] of [["bench", "RBF off"], ["bench-rbf", "RBF on"]]) {
    await page.goto(url.replace(/#.*$/, `#preset=fig4-7-corrected&sweep=${which}`));
    await page.reload();
    await page.waitForFunction(() => document.body.dataset.job === "sweep", null, { timeout: 60_000 });
    const s0 = await read();
    const t0 = Date.now();
    await page.waitForFunction(() => document.body.dataset.lastJob, null, { timeout: 400_000 });
    const s1 = await read();
    const wallSecs = (Date.now() - t0) / 1000;
    const [kind, jobSecs, rate, busyRate] = s1.lastJob.split(",");
    const sweepFrames = Number(s1.frames) - Number(s0.frames);
    if (kind !== "sweep" || !(sweepFrames > 5)) fail(`sweep: ${s1.lastJob}, ${sweepFrames} frames drawn meanwhile`);
    if (errors.length) fail(errors.join("\n"));
    console.log(`web sweep (20×20 × 20 s, ${label}): ${jobSecs} s, ${(Number(rate) / 1e6).toFixed(2)} M steps/s (${(Number(busyRate) / 1e6).toFixed(2)} M steps/s while simulating), ${(sweepFrames / wallSecs).toFixed(1)} frames/s meanwhile`);
  }
  console.log(`browser test passed: first frame after ${firstFrameMs} ms, frames ${frames[0]} → ${frames[1]}, simTime ${simTime[0]} → ${simTime[1]} s, 3D view ${width}×${height} at (${x}, ${y})`);
} finally {
  await browser.close();
}
