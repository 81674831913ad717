// Opens contactd-view's page in Debian's chromium (headless, driven by
// playwright-core), waits until the page says it is ready (and, with
// --contacts, until it draws contacts), takes a screenshot and writes what
// the checks need: every console message and page error, every request the
// page made, the camera's view-projection matrix, the canvas's place, what
// the page says it drew.
//
//   node view_browser.mjs URL OUT.png OUT.json [--contacts] [--timeout S] [--after-end S]
//
// --after-end S (live): after the contacts were seen, wait until no batch
// has come for S seconds (the stream ended), then read the page.
//
// The modules come from build/view/node_modules (NODE_PATH does not reach ES
// modules, so the path is given by CONTACTD_VIEW_VENDOR or found from here).
import { createRequire } from 'node:module';
import { writeFileSync } from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const vendor = process.env.CONTACTD_VIEW_VENDOR || path.join(here, '..', '..', '..', 'build', 'view', 'node_modules');
const require = createRequire(path.join(vendor, 'noop.js'));
const { chromium } = require('playwright-core');

const [url, png, out, ...rest] = process.argv.slice(2);
if (!url || !png || !out) {
  console.error('usage: node view_browser.mjs URL OUT.png OUT.json [--contacts] [--timeout S]');
  process.exit(2);
}
const wantContacts = rest.includes('--contacts');
const ti = rest.indexOf('--timeout');
const timeout = 1000 * (ti >= 0 ? parseFloat(rest[ti + 1]) : 60);

const result = { url, console: [], pageErrors: [], requests: [], failedRequests: [], timing: {} };
const t0 = Date.now();
// The flags of a closed network (no background connections, no sync, no
// component updates) and software WebGL (SwiftShader): there is no GPU here.
const browser = await chromium.launch({
  executablePath: process.env.CHROMIUM || '/usr/bin/chromium',
  headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--use-angle=swiftshader', '--enable-unsafe-swiftshader',
         '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update',
         '--disable-sync', '--disable-default-apps', '--disable-extensions'],
});
let rc = 0;
try {
  const page = await browser.newPage({ viewport: { width: 1400, height: 860 } });
  page.on('console', m => result.console.push({ type: m.type(), text: m.text() }));
  page.on('pageerror', e => result.pageErrors.push(String(e)));
  page.on('request', r => result.requests.push(r.url()));
  page.on('requestfailed', r => result.failedRequests.push(`${r.url()} ${r.failure()?.errorText}`));
  await page.goto(url, { waitUntil: 'load', timeout });
  result.timing.loaded_s = (Date.now() - t0) / 1000;
  await page.waitForFunction(() => window.contactdView && (window.contactdView.ready || window.contactdView.failed),
                             null, { timeout });
  const failed = await page.evaluate(() => window.contactdView.failed);
  if (failed) throw new Error('the page failed: ' + failed);
  if (wantContacts) {
    // Paused in the same turn of the page's event loop that saw the contacts,
    // so no later batch can replace them before the screenshot.
    await page.waitForFunction(() => {
      const v = window.contactdView;
      if (v.drawn.contacts.length > 0 && v.pause) { v.pause(true); return true; }
      return !!v.failed;
    }, null, { timeout });
  }
  // Live, the view is paused first: what is read below is what the screenshot shows.
  await page.evaluate(() => window.contactdView.pause && window.contactdView.pause(true));
  // Two animation frames: the last data is on the canvas.
  await page.evaluate(() => new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r))));
  result.timing.ready_s = (Date.now() - t0) / 1000;
  Object.assign(result, await page.evaluate(() => {
    const v = window.contactdView;
    return { mode: v.mode, t: v.t, tick: v.frame ? v.frame.tick : null, utime: v.frame ? v.frame.utime : null,
             q: v.frame ? v.frame.q : null, jointNames: v.jointNames, viewProjection: v.viewProjection(),
             canvasRect: v.canvasRect(), devicePixelRatio: window.devicePixelRatio, drawn: v.drawn,
             meshes: v.meshes, contactsMsg: v.contacts, stateText: document.getElementById('state').textContent,
             stateClass: document.getElementById('state').className, cause: document.getElementById('cause').textContent,
             batches: v.batches || 0, tints: v.tints, plotted: v.plotted, eventMarks: v.eventMarks,
             liveEvents: v.liveEvents, robotLinks: v.robotLinks, bodyText: document.body.innerText,
             playHTML: document.getElementById('play').innerHTML,
             axisLabels: v.axisLabels,
             sensorsTable: [...document.querySelectorAll('#sensors tbody tr')].map(tr => ({
               segment: tr.dataset.segment, f: tr.querySelector('.fn')?.textContent, m: tr.querySelector('.mn')?.textContent })),
             contactsTable: [...document.querySelectorAll('#contacts tbody tr')].map(tr => ({
               segment: tr.dataset.segment, f: tr.querySelector('.fn')?.textContent })) };
  }));
  // A page with the view's own data but nothing from its state in this
  // screenshot could not be told from a right one: the screenshot is taken
  // of exactly this drawn state (nothing redraws in log mode unless asked).
  await page.screenshot({ path: png });
  result.timing.done_s = (Date.now() - t0) / 1000;
  const ae = rest.indexOf('--after-end');
  if (ae >= 0) {
    // Live: resume, wait until no batch has come for S seconds (the stream
    // ended), then read what the page says now.
    const quiet = 1000 * parseFloat(rest[ae + 1]);
    await page.evaluate(() => window.contactdView.pause(false));
    await page.waitForFunction((q) => {
      const v = window.contactdView;
      if (v._lastBatches !== v.batches) { v._lastBatches = v.batches; v._since = performance.now(); }
      return performance.now() - v._since > q;
    }, quiet, { timeout, polling: 100 });
    result.afterEnd = await page.evaluate(() => {
      const v = window.contactdView;
      return { t: v.t, plotted: v.plotted, stateClass: document.getElementById('state').className,
               cause: document.getElementById('cause').textContent, liveEvents: v.liveEvents };
    });
  }
} catch (e) {
  result.error = String(e);
  rc = 1;
}
await browser.close();
writeFileSync(out, JSON.stringify(result, null, 1));
if (rc) console.error('view_browser: ' + result.error);
process.exit(rc);
