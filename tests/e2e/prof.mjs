import { chromium } from "playwright-core";
import { writeFileSync } from "node:fs";
const url = process.argv[2];
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--no-first-run"] });
const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
const page = await ctx.newPage();
const cdp = await ctx.newCDPSession(page);
await cdp.send("Profiler.enable");
await cdp.send("Profiler.setSamplingInterval", { interval: 200 });
await cdp.send("Profiler.start");
await page.goto(url);
await page.waitForFunction(() => Number(document.body.dataset.frames) >= 3, null, { timeout: 60000 });
const { profile } = await cdp.send("Profiler.stop");
const d = await page.evaluate(() => ({ ...document.body.dataset }));
console.log(["wasmDownloadMs","wasmInstantiatedMs","runnerStartMs","graphicsReadyMs","appCreatedMs","firstFrameMs"].map(k => `${k.replace("Ms","")} ${d[k]}`).join(", "));
writeFileSync("/tmp/prof/profile.cpuprofile", JSON.stringify(profile));
const byId = new Map(profile.nodes.map(n => [n.id, n]));
const parent = new Map();
for (const n of profile.nodes) for (const c of n.children ?? []) parent.set(c, n.id);
const self = new Map(), total = new Map();
profile.samples.forEach((id, i) => {
  const dt = (profile.timeDeltas[i] ?? 0) / 1000;
  const n = byId.get(id); const name = n.callFrame.functionName || `(${n.callFrame.url.split("/").pop()})`;
  self.set(name, (self.get(name) ?? 0) + dt);
  const seen = new Set();
  for (let x = id; x !== undefined; x = parent.get(x)) {
    const nm = byId.get(x).callFrame.functionName; if (!nm || seen.has(nm)) continue; seen.add(nm);
    total.set(nm, (total.get(nm) ?? 0) + dt);
  }
});
const top = (m, k) => [...m].sort((a, b) => b[1] - a[1]).slice(0, k).map(([n, t]) => `${t.toFixed(0).padStart(6)} ms  ${n.slice(0, 150)}`).join("\n");
console.log("== self\n" + top(self, 45));
console.log("== total\n" + top(total, 70));
await browser.close();
