// check_report_browser.cjs NODE_DIR CHROMIUM INDEX.html SCREENSHOT.png — opens divs-report's page
// in headless Chromium (Debian's, driven by puppeteer-core) and checks what a reader would see:
// no failed request, no console error or page error, every figure present with a visible size,
// every SVG figure with plotted elements, every image decoded. Keeps a full-page screenshot as
// the test's artefact. Prints "ok …" and exits 0, or "FAIL: reason" and exits 1.
"use strict";
const path = require("path");
const { createRequire } = require("module");

const [nodeDir, chromium, page, screenshot] = process.argv.slice(2);
if (!nodeDir || !chromium || !page || !screenshot) {
  console.error("usage: check_report_browser.cjs NODE_DIR CHROMIUM INDEX.html SCREENSHOT.png");
  process.exit(2);
}
const puppeteer = createRequire(path.join(path.resolve(nodeDir), "package.json"))("puppeteer-core");

async function main() {
  const problems = [];
  const browser = await puppeteer.launch({
    executablePath: chromium,
    headless: true,
    args: ["--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage"],
  });
  try {
    const tab = await browser.newPage();
    await tab.setViewport({ width: 1400, height: 1000 });
    tab.on("console", (m) => {
      if (m.type() === "error" || m.type() === "warning") problems.push(`console ${m.type()}: ${m.text()}`);
    });
    tab.on("pageerror", (e) => problems.push(`page error: ${e.message}`));
    tab.on("requestfailed", (r) => problems.push(`request failed: ${r.url().slice(0, 120)}`));
    tab.on("request", (r) => {
      const url = r.url();
      if (!url.startsWith("file:") && !url.startsWith("data:")) problems.push(`network request: ${url}`);
    });
    await tab.goto("file://" + path.resolve(page), { waitUntil: "load" });
    const figures = await tab.evaluate(() =>
      [...document.querySelectorAll(
        "section[id^='fig-'],figure[id^='fig-'],div[id^='fig-'],svg[id^='fig-'],table[id^='fig-']")].map((el) => {
        const box = el.getBoundingClientRect();
        const svgs = el.tagName.toLowerCase() === "svg" ? [el] : [...el.querySelectorAll("svg")];
        const images = [...el.querySelectorAll("img")];
        return {
          id: el.id,
          width: box.width,
          height: box.height,
          svgs: svgs.length,
          plotted: svgs.reduce((n, s) => n + s.querySelectorAll("polyline,path,circle,rect,image,line").length, 0),
          images: images.length,
          broken: images.filter((i) => !i.complete || i.naturalWidth === 0).length,
        };
      }));
    const expected = [  // the report's sections, each holding its figures
      "fig-paths", "fig-shift", "fig-likelihood", "fig-thumbnails", "fig-commands", "fig-timeline"];
    for (const prefix of expected) {
      if (!figures.some((f) => f.id === prefix)) problems.push(`no figure ${prefix}`);
    }
    for (const f of figures) {
      if (f.width < 50 || f.height < 50) problems.push(`${f.id}: ${f.width}x${f.height} px on the page`);
      if (f.svgs === 0 && f.images === 0) problems.push(`${f.id}: neither an SVG nor an image`);
      if (f.svgs > 0 && f.plotted === 0) problems.push(`${f.id}: its SVG draws nothing`);
      if (f.broken > 0) problems.push(`${f.id}: ${f.broken} image(s) did not decode`);
    }
    const summary = await tab.evaluate(() => document.querySelector("#summary") !== null);
    if (!summary) problems.push("no summary table");
    await tab.screenshot({ path: screenshot, fullPage: true });
    if (problems.length > 0) {
      console.log("FAIL: " + problems.join("; "));
      process.exitCode = 1;
    } else {
      console.log(`ok ${page}: ${figures.length} figures, no failed request, no console error; ` +
                  `screenshot ${screenshot}`);
    }
  } finally {
    await browser.close();
  }
}

main().catch((e) => {
  console.log("FAIL: " + (e.stack || e));
  process.exit(1);
});
