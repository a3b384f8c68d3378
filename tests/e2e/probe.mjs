import { chromium } from "playwright-core";
const url = process.argv[2];
const n = Number(process.argv[3] || 5);
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true,
  args: ["--no-sandbox", "--disable-gpu", "--no-first-run"] });
const ctx = await browser.newContext({ viewport: { width: 1280, height: 800 } });
for (let i = 0; i < n; i++) {
  const page = await ctx.newPage();
  const t0 = Date.now();
  page.on("console", (m) => { if (m.text().includes("PROBE")) console.log(`  ${Date.now()-t0} ${m.text()}`); });
  await page.goto(url);
  await page.waitForFunction(() => document.body.dataset.firstFrameMs, null, { timeout: 60000 });
  const d = await page.evaluate(() => ({ ...document.body.dataset }));
  console.log(["wasmDownloadMs","wasmInstantiatedMs","runnerStartMs","graphicsReadyMs","appCreatedMs","firstUiMs","firstFrameMs"].map(k => `${k.replace("Ms","")} ${d[k]}`).join(", "));
  await page.close();
}
await browser.close();
