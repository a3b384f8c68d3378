import { chromium } from "playwright-core";
const [url, secs] = process.argv.slice(2);
const browser = await chromium.launch({ executablePath: "/usr/bin/chromium", headless: true, args: ["--no-sandbox", "--disable-gpu"] });
const page = await (await browser.newContext({ viewport: { width: 1280, height: 800 } })).newPage();
await page.goto(url);
await page.waitForTimeout(+secs * 1000);
console.log("frames", await page.evaluate(() => document.body.dataset.frames));
await browser.close();
