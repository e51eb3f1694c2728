// Opens a report page in headless Chromium (Debian's, through playwright-core) and checks what a
// reader would see: no console error, no failed request, every image decoded with content, and
// a full-page screenshot that is not blank. Usage (from .ci/run):
//   NODE_PATH=.ci/node/node_modules node tests/browser_check.cjs REPORT.html SHOT.png
// Prints one JSON object; exits 1 on any failure.
const path = require('path');
const { chromium } = require('playwright-core');

// Fraction of pixels that are not near-white, computed in the page on a canvas.
const inkOf = `(img) => {
  const c = document.createElement('canvas');
  c.width = img.naturalWidth; c.height = img.naturalHeight;
  const ctx = c.getContext('2d');
  ctx.drawImage(img, 0, 0);
  const d = ctx.getImageData(0, 0, c.width, c.height).data;
  let ink = 0;
  for (let k = 0; k < d.length; k += 4) {
    if (d[k] < 235 || d[k + 1] < 235 || d[k + 2] < 235) ink++;
  }
  return c.width * c.height > 0 ? ink / (c.width * c.height) : 0;
}`;

(async () => {
  const [page_path, shot] = process.argv.slice(2);
  const browser = await chromium.launch({
    executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
    args: ['--no-sandbox'],
  });
  const page = await browser.newPage({ viewport: { width: 1200, height: 900 } });
  const errors = [];
  page.on('console', (m) => { if (m.type() === 'error') errors.push('console: ' + m.text()); });
  page.on('pageerror', (e) => errors.push('page error: ' + e));
  page.on('requestfailed', (r) => errors.push('request failed: ' + r.url()));
  await page.goto('file://' + path.resolve(page_path), { waitUntil: 'load' });
  const images = await page.evaluate(async (inkSrc) => {
    const ink = eval(inkSrc);
    const out = [];
    for (const img of Array.from(document.images)) {
      let decoded = true;
      await img.decode().catch(() => { decoded = false; });
      out.push({ alt: img.alt, decoded, width: img.naturalWidth, height: img.naturalHeight,
        ink: decoded ? ink(img) : 0 });
    }
    return out;
  }, inkOf);
  const png = await page.screenshot({ path: shot, fullPage: true });
  // The screenshot read back through the browser's own decoder.
  const viewer = await browser.newPage();
  await viewer.setContent('<img id="s" src="data:image/png;base64,' + png.toString('base64') + '">');
  const screenshot = await viewer.evaluate(async (inkSrc) => {
    const img = document.getElementById('s');
    await img.decode();
    return { width: img.naturalWidth, height: img.naturalHeight, ink: eval(inkSrc)(img) };
  }, inkOf);
  await browser.close();
  for (const i of images) {
    if (!i.decoded || i.width === 0 || i.ink < 0.001) errors.push('image not shown: ' + i.alt);
  }
  if (images.length === 0) errors.push('the page has no images');
  if (screenshot.ink < 0.01) errors.push('the screenshot is blank');
  console.log(JSON.stringify({ ok: errors.length === 0, errors, images: images.length, screenshot }));
  process.exit(errors.length === 0 ? 0 : 1);
})().catch((e) => { console.log(JSON.stringify({ ok: false, errors: [String(e)] })); process.exit(1); });
