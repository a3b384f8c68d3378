import { chromium } from "playwright-core";
const url = process.argv[2];
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
for (let i = 0; i < Number(process.argv[3] || 1); i++) {
  await page.goto(url);
  await page.waitForTimeout(3000);
  console.log(await page.evaluate(() => [document.body.dataset.job, document.body.dataset.error].join("|")));
  await page.waitForFunction(() => document.body.dataset.lastJob, null, { timeout: 400000 });
  console.log(await page.evaluate(() => document.body.dataset.lastJob));
  await page.goto("about:blank");
}
await browser.close();
