// Unit tests of the viewer's HTTP server (server.mjs): node --test test/server.test.mjs
// A tiny run folder is made in a temporary directory; requests go to the loopback interface only.
import assert from 'node:assert/strict';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import test from 'node:test';
import { serve, readLoggedPlacement } from '../server.mjs';

const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'toro_viewer_server_'));
const run = path.join(tmp, 'run');
fs.mkdirSync(path.join(run, 'recording'), { recursive: true });
fs.mkdirSync(path.join(run, 'logs'));
fs.writeFileSync(path.join(run, 'recording', 'bridge.csv'), 'tick,time\n0,0\n');
fs.writeFileSync(path.join(run, 'recording', 'estimator.csv'), 'tick,time\n0,0\n');
fs.writeFileSync(path.join(tmp, 'secret.txt'), 'outside the run folder\n');
fs.symlinkSync(path.join(tmp, 'secret.txt'), path.join(run, 'link_out.txt'));
fs.writeFileSync(
  path.join(run, 'launch.json'),
  JSON.stringify({ variables: { scenario: 'wall', bridge: 'sim', mode: 'lockstep', ticks: '600' } }),
);
fs.writeFileSync(
  path.join(run, 'logs', 'sim_bridge.log'),
  "2026-12-17T08:20:56.728Z sim_bridge: Bullet world (btMultiBody, float64): scenario 'wall' (/x/wall.yaml), " +
    '27 joints, 79.2 kg, control period 0.001 s, 2 substeps, 50 solver iterations, wall at x = 0.94 m; mode lockstep\n',
);

let base;
let server;
test.before(async () => {
  ({ server, url: base } = await serve(run, { port: 0 }));
});
test.after(() => {
  server.close();
  fs.rmSync(tmp, { recursive: true, force: true });
});

/** A raw request (no URL normalisation by a client library), resolving { status, body }. */
function request(method, rawPath) {
  const u = new URL(base);
  return new Promise((resolve, reject) => {
    const req = http.request({ host: u.hostname, port: u.port, method, path: rawPath }, (res) => {
      let body = '';
      res.on('data', (d) => (body += d));
      res.on('end', () => resolve({ status: res.statusCode, type: res.headers['content-type'], body }));
    });
    req.on('error', reject);
    req.end();
  });
}

test('serves the page, the run files, the URDF and the allowed packages', async () => {
  assert.equal((await request('GET', '/')).status, 200);
  const csv = await request('GET', '/run/recording/bridge.csv');
  assert.equal(csv.status, 200);
  assert.equal(csv.body, 'tick,time\n0,0\n');
  assert.match(csv.type, /text\/csv/);
  const urdf = await request('GET', '/robot/robot.urdf');
  assert.equal(urdf.status, 200);
  assert.match(urdf.body, /<robot name="toro">/);
  assert.equal((await request('GET', '/modules/three/build/three.module.js')).status, 200);
  assert.equal((await request('GET', '/app/main.js')).status, 200);
});

test('run.json: scenario, recordings, the scene from the scenario file and the logged placement', async () => {
  const r = await request('GET', '/api/run.json');
  assert.equal(r.status, 200);
  const info = JSON.parse(r.body);
  assert.equal(info.scenario, 'wall');
  assert.equal(info.bridge, 'sim');
  assert.deepEqual(info.recording, ['bridge.csv', 'estimator.csv']);
  assert.equal(info.scenario_file, 'sim_bridge/config/scenarios/wall.yaml');
  assert.equal(info.scene.wall.distance, 'hands');
  assert.deepEqual(info.scene.wall.size, [0.2, 3.0, 2.5]);
  assert.equal(info.logged_placement.wall_x, 0.94);
  assert.equal(info.logged_placement.source, 'logs/sim_bridge.log');
  assert.equal(info.urdf_file, undefined); // no local paths of the serving machine beyond the repo's
});

test('refuses paths that leave their root, other packages and every method but GET/HEAD', async () => {
  for (const p of [
    '/run/%2e%2e/secret.txt',
    '/run/recording/%2e%2e/%2e%2e/secret.txt',
    '/run/..%2fsecret.txt',
    '/run/link_out.txt',
    '/modules/three/%2e%2e/puppeteer-core/package.json',
    '/robot/%2e%2e/%2e%2e/README.md',
  ]) {
    const r = await request('GET', p);
    assert.equal(r.status, 403, `${p}: ${r.status} ${r.body}`);
    assert.doesNotMatch(r.body, /outside the run folder/);
  }
  assert.equal((await request('GET', '/modules/puppeteer-core/package.json')).status, 403);
  assert.equal((await request('GET', '/run/recording/none.csv')).status, 404);
  assert.equal((await request('GET', '/elsewhere')).status, 404);
  assert.equal((await request('POST', '/run/recording/bridge.csv')).status, 405);
  assert.equal((await request('PUT', '/run/recording/x.csv')).status, 405);
  assert.equal(fs.existsSync(path.join(run, 'recording', 'x.csv')), false);
});

test('readLoggedPlacement reads the chair line of the CAN path emulator', () => {
  const d = fs.mkdtempSync(path.join(os.tmpdir(), 'toro_viewer_log_'));
  fs.mkdirSync(path.join(d, 'logs'));
  fs.writeFileSync(
    path.join(d, 'logs', 'drive_emulator.log'),
    "x drive_emulator: Bullet world (btMultiBody, float64): scenario 'chair' (/r/chair.yaml), 27 joints, " +
      'seat top 0.552 m, armrests 0.8/0.79 m\n',
  );
  const p = readLoggedPlacement(d);
  assert.equal(p.source, 'logs/drive_emulator.log');
  assert.equal(p.scenario_file, '/r/chair.yaml');
  assert.equal(p.seat_top, 0.552);
  assert.deepEqual(p.armrest_top, [0.8, 0.79]);
  assert.equal(p.wall_x, null);
  fs.rmSync(d, { recursive: true, force: true });
});
