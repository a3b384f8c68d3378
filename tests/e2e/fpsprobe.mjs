import { chromium } from "playwright-core";
const base = process.argv[2];
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
for (const frag of process.argv.slice(3)) {
  await page.goto(base + "#" + frag);
  await page.waitForFunction(() => document.body.dataset.ready === "1", null, { timeout: 60000 });
  await page.waitForTimeout(1500);
  const sample = () => page.evaluate(() => ({ now: performance.now(), ...document.body.dataset }));
  const [p, q] = [await sample(), await page.waitForTimeout(4000).then(sample)];
  const secs = (q.now - p.now) / 1000;
  console.log(`${((q.frames - p.frames) / secs).toFixed(1).padStart(5)} fps  pace ${((q.simTime - p.simTime) / secs).toFixed(2)}  ${frag} ${q.error ?? ""}`);
  await page.goto("about:blank");
}
await browser.close();
