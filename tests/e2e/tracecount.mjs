import { readFileSync } from "node:fs";
const [file, frames] = process.argv.slice(2);
const t = JSON.parse(readFileSync(file, "utf8"));
const ev = t.traceEvents ?? t;
const cnt = new Map();
for (const e of ev) { if (e.ph === "X" || e.ph === "B" || e.ph === "i" || e.ph === "I") cnt.set(e.name, (cnt.get(e.name) ?? 0) + 1); }
for (const [k, c] of [...cnt].sort((a, b) => b[1] - a[1]).slice(0, 60)) console.log(`${(c / frames).toFixed(1).padStart(8)} /frame  ${k}`);
