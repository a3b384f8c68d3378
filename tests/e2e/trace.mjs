import { chromium } from "playwright-core";
import { readFileSync } from "node:fs";
const [base, frag, out] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
await page.goto(base + "#" + frag);
await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60000 });
await page.waitForTimeout(1500);
const f0 = Number(await page.evaluate(() => document.body.dataset.frames));
await browser.startTracing(page, { path: out, categories: ["gpu", "gpu.angle", "viz", "cc", "benchmark", "toplevel", "v8", "blink", "disabled-by-default-gpu.service", "disabled-by-default-gpu.device", "disabled-by-default-gpu.angle", "disabled-by-default-gpu.decoder"] });
await page.waitForTimeout(3000);
await browser.stopTracing();
const f1 = Number(await page.evaluate(() => document.body.dataset.frames));
const frames = f1 - f0;
const t = JSON.parse(readFileSync(out, "utf8"));
const ev = t.traceEvents ?? t;
const threads = new Map();
for (const e of ev) if (e.ph === "M" && e.name === "thread_name") threads.set(`${e.pid}:${e.tid}`, e.args.name);
const sum = new Map();
const open = new Map();
for (const e of ev) {
  const th = threads.get(`${e.pid}:${e.tid}`) ?? e.tid;
  let d = 0;
  if (e.ph === "X") d = e.dur ?? 0;
  else if (e.ph === "B") { open.set(`${e.pid}:${e.tid}:${e.name}`, e.ts); continue; }
  else if (e.ph === "E") { const k = `${e.pid}:${e.tid}:${e.name}`; if (open.has(k)) { d = e.ts - open.get(k); open.delete(k);} }
  else continue;
  const key = `${th} | ${e.name}`;
  sum.set(key, (sum.get(key) ?? 0) + d);
}
console.log(`frames ${frames} in 3 s`);
for (const [k, d] of [...sum].sort((a, b) => b[1] - a[1]).slice(0, 40)) console.log(`${(d / 1000 / frames).toFixed(2).padStart(8)} ms/frame  ${k}`);
await browser.close();
