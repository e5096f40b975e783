// Headless-Chromium test of the replay page on one run folder:
//   node test/viewer_test.mjs RUN_DIR [--t0 S] [--t1 S] [--out DIR]
// Serves RUN_DIR with server.mjs, loads the page in Debian's chromium (puppeteer-core, software WebGL),
// waits for the page's explicit ready flag, and checks: no console errors or failed requests, the robot
// has the 27 joints bridge.csv records, a slider move moves the robot (two screenshots of the 3D view
// differ where the robot and its overlays are and nowhere else), the scene placement agrees with the
// simulator's log. Screenshots go to OUT (default RUN_DIR/viewer/): screenshot.png (the whole page at
// the switch, or halfway through a run without one),
// frame_a.png, frame_b.png (the 3D view at t0 and t1). Exit 0 = every check passed.
// Exit 77 (ctest's skip) when no Chromium is found: set CHROMIUM to its path if it is elsewhere.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import puppeteer from 'puppeteer-core';
import { PNG } from 'pngjs';
import { serve } from '../server.mjs';

const WIDTH = 1280;
const HEIGHT = 800;
const READY_TIMEOUT_MS = 45000;

function parseArgs(argv) {
  const o = { run: null, t0: null, t1: null, out: null };
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--t0' || a === '--t1') o[a.slice(2)] = Number(argv[++i]);
    else if (a === '--out') o.out = argv[++i];
    else if (!o.run) o.run = a;
    else throw new Error(`unexpected argument '${a}'`);
  }
  if (!o.run) throw new Error('usage: viewer_test.mjs RUN_DIR [--t0 S] [--t1 S] [--out DIR]');
  for (const k of ['t0', 't1']) if (o[k] !== null && !Number.isFinite(o[k])) throw new Error(`--${k}: not a number`);
  return o;
}

function findChromium() {
  if (process.env.CHROMIUM) {
    if (fs.existsSync(process.env.CHROMIUM)) return process.env.CHROMIUM;
    throw new Error(`CHROMIUM='${process.env.CHROMIUM}' does not exist`);
  }
  for (const c of ['/usr/bin/chromium', '/usr/bin/chromium-browser']) if (fs.existsSync(c)) return c;
  try {
    return execFileSync('sh', ['-c', 'command -v chromium || command -v chromium-browser'], { encoding: 'utf8' }).trim() || null;
  } catch {
    return null;
  }
}

/** Counts pixels whose colour differs (any channel by more than 8) inside and outside the rectangle. */
function diffPixels(a, b, rect) {
  if (a.width !== b.width || a.height !== b.height) throw new Error('screenshots of different sizes');
  let inside = 0;
  let outside = 0;
  let outsideTotal = 0;
  const outsideSamples = [];
  for (let y = 0; y < a.height; ++y) {
    for (let x = 0; x < a.width; ++x) {
      const k = (y * a.width + x) * 4;
      const changed =
        Math.abs(a.data[k] - b.data[k]) > 8 ||
        Math.abs(a.data[k + 1] - b.data[k + 1]) > 8 ||
        Math.abs(a.data[k + 2] - b.data[k + 2]) > 8;
      const isIn = x >= rect.x0 && x <= rect.x1 && y >= rect.y0 && y <= rect.y1;
      if (!isIn) ++outsideTotal;
      if (!changed) continue;
      if (isIn) ++inside;
      else {
        ++outside;
        if (outsideSamples.length < 5) outsideSamples.push([x, y]);
      }
    }
  }
  return { inside, outside, outsideTotal, outsideSamples };
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const chromium = findChromium();
  if (!chromium) {
    console.log('viewer_test: SKIPPED: no Chromium (apt-get install chromium, or set CHROMIUM=/path/to/chromium)');
    process.exit(77);
  }
  const outDir = opts.out || path.join(opts.run, 'viewer');
  fs.mkdirSync(outDir, { recursive: true });
  const results = [];
  const check = (ok, what, detail = '') => {
    results.push(ok);
    console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}${detail ? `: ${detail}` : ''}`);
  };

  const { server, url } = await serve(opts.run, { port: 0 });
  const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'toro_viewer_chromium_'));
  let browser = null;
  try {
    browser = await puppeteer.launch({
      executablePath: chromium,
      headless: true,
      userDataDir: profile,
      protocolTimeout: 60000,
      args: [
        '--no-sandbox', // CI runs as root
        '--disable-dev-shm-usage',
        '--use-angle=swiftshader', // software WebGL: no GPU on the test machines
        '--enable-unsafe-swiftshader',
        '--hide-scrollbars',
        '--mute-audio',
        '--no-first-run',
        '--disable-extensions',
        `--window-size=${WIDTH},${HEIGHT}`,
      ],
    });
    const page = await browser.newPage();
    await page.setViewport({ width: WIDTH, height: HEIGHT, deviceScaleFactor: 1 });
    const errors = [];
    page.on('console', (m) => {
      if (m.type() === 'error') errors.push(`console: ${m.text()}`);
    });
    page.on('pageerror', (e) => errors.push(`page error: ${e.message}`));
    page.on('requestfailed', (r) => errors.push(`request failed: ${r.url()} ${r.failure() && r.failure().errorText}`));
    page.on('response', (r) => {
      if (r.status() >= 400) errors.push(`HTTP ${r.status()}: ${r.url()}`);
    });

    const started = Date.now();
    await page.goto(url, { waitUntil: 'load', timeout: READY_TIMEOUT_MS });
    await page.waitForFunction('window.__viewerReady === true || window.__viewerError !== undefined', {
      timeout: READY_TIMEOUT_MS,
      polling: 100,
    });
    const pageError = await page.evaluate(() => window.__viewerError);
    check(pageError === undefined, 'the page loads the run', pageError || `${Date.now() - started} ms`);
    if (pageError !== undefined) throw new Error(pageError);

    const v = await page.evaluate(() => ({
      joints: window.viewer.jointNames,
      recorded: window.viewer.recordedJoints,
      t0: window.viewer.t0,
      tEnd: window.viewer.tEnd,
      base: window.viewer.baseSource,
      placement: window.viewer.placement,
      timeline: window.viewer.timeline,
    }));
    check(v.joints.length === 27, 'the robot has 27 joints', `${v.joints.length}`);
    const missing = v.recorded.filter((j) => !v.joints.includes(j));
    check(
      v.recorded.length === 27 && missing.length === 0,
      "bridge.csv's 27 joints are the robot's",
      missing.length ? `missing ${missing.join(', ')}` : '',
    );
    check(v.base !== null, 'a base pose source', `${v.base}`);
    check(v.timeline.segments.length > 0, 'a phase timeline', v.timeline.segments.map((s) => s.phase).join(' → '));
    const logged = await page.evaluate(() => fetch('/api/run.json').then((r) => r.json()));
    // With the ground-truth base the first pose is the simulator's spawn pose: its rule must give its wall.
    if (v.base === 'truth' && v.placement.wall_x_fk !== null && logged.logged_placement.wall_x !== null) {
      const d = Math.abs(v.placement.wall_x_fk - logged.logged_placement.wall_x);
      check(
        d < 0.003,
        "the wall placed by the simulator's rule from the first pose agrees with its log",
        `${v.placement.wall_x_fk.toFixed(4)} vs ${logged.logged_placement.wall_x} m`,
      );
    }

    const t0 = opts.t0 ?? v.t0;
    const t1 = opts.t1 ?? v.tEnd;
    const canvas = await page.evaluate(() => {
      const r = document.querySelector('#view3d canvas').getBoundingClientRect();
      return { x: r.left, y: r.top, width: r.width, height: r.height };
    });
    const shot = async (t, file) => {
      const row = await page.evaluate((tt) => window.viewer.seek(tt), t);
      // Two animation frames: the seek rendered already; this lets the compositor present it.
      await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
      const box = await page.evaluate(() => window.viewer.dynamicScreenBox());
      const buf = await page.screenshot({ clip: canvas, type: 'png' });
      fs.writeFileSync(path.join(outDir, file), buf);
      return { row, box, png: PNG.sync.read(Buffer.from(buf)) };
    };
    // At the switch (else halfway) the robot is on its feet: a support polygon and the sole forces.
    const sw = v.timeline.events.find((e) => e.kind === 'switch');
    const shotTime = sw && sw.t <= v.tEnd ? sw.t : (v.t0 + v.tEnd) / 2;
    const feet = await page.evaluate((tt) => {
      window.viewer.seek(tt);
      return { hull: window.viewer.supportHullSize(), arrows: window.viewer.visibleArrows() };
    }, shotTime);
    check(
      feet.hull >= 4 && feet.arrows.includes('r_sole') && feet.arrows.includes('l_sole'),
      'the support polygon and the sole forces are drawn',
      `${feet.hull} hull vertices, force arrows at ${feet.arrows.join(', ') || 'no contact'}`,
    );
    const a = await shot(t0, 'frame_a.png');
    const b = await shot(t1, 'frame_b.png');
    check(b.row > a.row, 'the slider moved to a later row', `rows ${a.row} → ${b.row}`);
    const margin = 6;
    const rect = {
      x0: Math.floor(Math.min(a.box.x0, b.box.x0)) - margin,
      y0: Math.floor(Math.min(a.box.y0, b.box.y0)) - margin,
      x1: Math.ceil(Math.max(a.box.x1, b.box.x1)) + margin,
      y1: Math.ceil(Math.max(a.box.y1, b.box.y1)) + margin,
    };
    const d = diffPixels(a.png, b.png, rect);
    const rectText = `robot box [${rect.x0}, ${rect.y0}]–[${rect.x1}, ${rect.y1}] of ${a.png.width}×${a.png.height}`;
    check(d.inside >= 1000, 'moving the slider moves the robot', `${d.inside} pixels changed inside the ${rectText}`);
    check(
      d.outsideTotal > 0.3 * a.png.width * a.png.height && d.outside <= 0.0005 * d.outsideTotal,
      'nothing changed away from the robot',
      `${d.outside} of ${d.outsideTotal} pixels outside${d.outsideSamples.length ? `, e.g. ${JSON.stringify(d.outsideSamples)}` : ''}`,
    );

    // The estimator's base pose (what a run on the robot has): its position, the right sole flat.
    const sources = await page.evaluate(() => window.viewer.baseSources);
    if (sources.includes('estimate')) {
      const tm = (v.t0 + v.tEnd) / 2;
      const est = await page.evaluate((tt) => {
        window.viewer.setBaseSource('estimate');
        window.viewer.seek(tt);
        return window.viewer.pose();
      }, tm);
      const rows = fs.readFileSync(path.join(opts.run, 'recording', 'estimator.csv'), 'utf8').trim().split('\n');
      const head = rows[0].split(',');
      const tick = await page.evaluate((r) => window.viewer.tickOf(r), est.row);
      // The estimator's row of that tick (the page holds the last valid estimate where it had none).
      const line = rows
        .slice(1)
        .filter((l) => Number(l.split(',')[0]) <= tick && l.split(',')[head.indexOf('valid')] === '1')
        .pop();
      const want = line ? ['base_x', 'base_y', 'base_z'].map((c) => Number(line.split(',')[head.indexOf(c)])) : null;
      const err = want ? Math.max(...want.map((w, k) => Math.abs(w - est.base[k]))) : Infinity;
      const q = est.r_sole_quat;
      const tilt = 2 * Math.acos(Math.min(1, Math.abs(q[3])));
      check(
        err < 1e-6 && tilt < 1e-6,
        "with the estimator's base pose the pelvis is at its base position, the right sole flat",
        `tick ${tick}: position error ${err.toExponential(1)} m, sole tilt ${tilt.toExponential(1)} rad`,
      );
      if (sources[0] !== 'estimate') await page.evaluate((id) => window.viewer.setBaseSource(id), sources[0]);
    }

    // Play advances the replay by itself (the animation loop), pause stops it.
    await page.evaluate(() => window.viewer.seek(window.viewer.t0));
    await page.click('#play');
    let played = true;
    try {
      await page.waitForFunction('window.viewer.row > 50', { timeout: 20000, polling: 50 });
    } catch {
      played = false;
    }
    await page.click('#play');
    const paused = await page.evaluate(async () => {
      const r0 = window.viewer.row;
      await new Promise((r) => setTimeout(r, 300));
      return { r0, r1: window.viewer.row };
    });
    check(played && paused.r0 === paused.r1, 'play advances the replay, pause holds it', `paused at row ${paused.r0}`);

    // The picture kept in the run folder: the whole page at the switch.
    await page.evaluate((tt) => window.viewer.seek(tt), shotTime);
    await page.evaluate(() => new Promise((r) => requestAnimationFrame(() => requestAnimationFrame(r))));
    const file = path.join(outDir, 'screenshot.png');
    fs.writeFileSync(file, await page.screenshot({ type: 'png' }));
    check(fs.statSync(file).size > 10000, 'a screenshot saved in the run folder', `${file} (t = ${shotTime.toFixed(3)} s)`);
    check(errors.length === 0, 'no console errors or failed requests', errors.slice(0, 5).join(' | '));
  } finally {
    if (browser) await browser.close();
    server.close();
    fs.rmSync(profile, { recursive: true, force: true });
  }
  const failed = results.filter((r) => !r).length;
  console.log(`viewer_test: ${results.length - failed} passed, ${failed} failed`);
  process.exit(failed ? 1 : 0);
}

const guard = setTimeout(() => {
  console.log('viewer_test: FAIL: no result within 100 s');
  process.exit(1);
}, 100000);
guard.unref();
main().catch((e) => {
  console.log(`viewer_test: FAIL: ${e.message}`);
  process.exit(1);
});
