import { chromium } from "playwright-core";
const base = process.argv[2];
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
for (const qs of process.argv.slice(3)) {
  await page.goto(base + "?" + qs);
  await page.waitForTimeout(1000);
  const s = () => page.evaluate(() => ({ now: performance.now(), f: +document.body.dataset.frames }));
  const a = await s(); await page.waitForTimeout(+(process.env.SECS ?? 3) * 1000); const b = await s();
  console.log(`${((b.f - a.f) / (b.now - a.now) * 1000).toFixed(1).padStart(5)} fps  ${qs}`);
}
await browser.close();
