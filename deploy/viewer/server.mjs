#!/usr/bin/env node
// toro_view server: serves the replay page, one run folder (read-only), the robot's URDF (and any meshes
// beside it) and the three npm packages the page imports, on the loopback interface. No framework: the
// page needs a handful of GET routes and nothing else.
//
//   node server.mjs RUN_DIR [--port N] [--host ADDR]      (deploy/viewer/toro_view wraps it)
//
// Routes (GET/HEAD only; every other method is 405):
//   /                      the page (web/index.html)         /app/<file>      web/<file>
//   /modules/<pkg>/<path>  node_modules/<pkg>/<path> for three, urdf-loader, uplot (the import map's targets)
//   /robot/<path>          the folder of the scenario's URDF (robot.urdf = the URDF itself)
//   /run/<path>            the run folder
//   /api/run.json          what the page needs to know about the run (scenario, bridge, files, scene)
// A path that leaves its root (.., an absolute path, a symlink pointing out) is refused with 403.
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { load as loadYaml } from 'js-yaml';

const here = path.dirname(fileURLToPath(import.meta.url));
export const repoRoot = path.resolve(here, '../..');
const webRoot = path.join(here, 'web');
const modulesRoot = process.env.TORO_VIEWER_NODE_MODULES || path.join(here, 'node_modules');
const servedPackages = new Set(['three', 'urdf-loader', 'uplot']);

const contentTypes = {
  '.html': 'text/html; charset=utf-8',
  '.js': 'text/javascript; charset=utf-8',
  '.mjs': 'text/javascript; charset=utf-8',
  '.css': 'text/css; charset=utf-8',
  '.json': 'application/json; charset=utf-8',
  '.csv': 'text/csv; charset=utf-8',
  '.log': 'text/plain; charset=utf-8',
  '.txt': 'text/plain; charset=utf-8',
  '.yaml': 'text/plain; charset=utf-8',
  '.urdf': 'application/xml; charset=utf-8',
  '.xml': 'application/xml; charset=utf-8',
  '.svg': 'image/svg+xml',
  '.png': 'image/png',
  '.stl': 'model/stl',
  '.dae': 'model/vnd.collada+xml',
};

/** Thrown for a request that must not be served; `status` is the HTTP status to answer with. */
class HttpError extends Error {
  constructor(status, message) {
    super(message);
    this.status = status;
  }
}

/**
 * The real path of `rel` inside `root`, or an HttpError: 403 when it leaves the root (lexically or through
 * a symlink), 404 when it does not exist. `rel` is the URL-decoded remainder of the request path.
 */
export function resolveInside(root, rel) {
  if (rel.includes('\0')) throw new HttpError(400, 'NUL in path');
  const rootReal = fs.realpathSync(root);
  const parts = rel.split(/[\\/]+/).filter((p) => p.length > 0);
  if (parts.some((p) => p === '..')) throw new HttpError(403, `path leaves its root: ${rel}`);
  const lexical = path.join(rootReal, ...parts);
  let real;
  try {
    real = fs.realpathSync(lexical);
  } catch {
    throw new HttpError(404, `not found: ${rel}`);
  }
  if (real !== rootReal && !real.startsWith(rootReal + path.sep)) {
    throw new HttpError(403, `path leaves its root through a link: ${rel}`);
  }
  return real;
}

/** The run folder's launch.json, or {} when it is missing or unreadable (then the page says so). */
function readLaunch(runDir) {
  try {
    return JSON.parse(fs.readFileSync(path.join(runDir, 'launch.json'), 'utf8'));
  } catch {
    return {};
  }
}

/**
 * The placement line the simulator (sim_bridge, or drive_emulator on the CAN path) logged at start-up:
 * "... scenario 'wall' (/path/wall.yaml), ..., wall at x = 0.94 m" / "seat top 0.552 m, armrests 0.8/0.8 m".
 * These are the values the simulator resolved ("hands", "contact"); null fields where not logged.
 */
export function readLoggedPlacement(runDir) {
  const out = { source: null, scenario_file: null, wall_x: null, seat_top: null, armrest_top: null };
  for (const name of ['sim_bridge.log', 'drive_emulator.log']) {
    let text;
    try {
      text = fs.readFileSync(path.join(runDir, 'logs', name), 'utf8');
    } catch {
      continue;
    }
    const line = text.split('\n').find((l) => l.includes('Bullet world'));
    if (!line) continue;
    out.source = `logs/${name}`;
    const file = line.match(/scenario '[^']*' \(([^)]*)\)/);
    if (file) out.scenario_file = file[1];
    const wall = line.match(/wall at x = ([-+0-9.eE]+) m/);
    if (wall) out.wall_x = Number(wall[1]);
    const seat = line.match(/seat top ([-+0-9.eE]+) m, armrests ([-+0-9.eE]+)\/([-+0-9.eE]+) m/);
    if (seat) {
      out.seat_top = Number(seat[1]);
      out.armrest_top = [Number(seat[2]), Number(seat[3])];
    }
    break;
  }
  return out;
}

/**
 * The scenario file of the run: a name is sim_bridge/config/scenarios/<name>.yaml of this repository; a
 * path is taken as the simulator logged it, else relative to the run's launch directory (unknown here:
 * the repository root is tried).
 */
function scenarioFile(scenario, logged) {
  if (!scenario) return null;
  if (!scenario.includes('/') && !scenario.endsWith('.yaml')) {
    return path.join(repoRoot, 'sim_bridge/config/scenarios', `${scenario}.yaml`);
  }
  for (const p of [logged.scenario_file, path.resolve(repoRoot, scenario)]) {
    if (p && fs.existsSync(p)) return p;
  }
  return null;
}

/** Everything the page learns about the run besides the CSV files it fetches itself. */
export function runInfo(runDir) {
  const launch = readLaunch(runDir);
  const vars = launch.variables || {};
  const logged = readLoggedPlacement(runDir);
  const scenario = vars.scenario || null;
  const info = {
    run_name: path.basename(path.resolve(runDir)),
    launch_found: Object.keys(launch).length > 0,
    scenario,
    bridge: vars.bridge || null,
    mode: vars.mode || null,
    ticks: vars.ticks || null,
    push: vars.push || null,
    exit: launch.launcher ? { code: launch.launcher.exit_code, message: launch.launcher.message } : null,
    recording: [],
    scene: null,
    scene_error: null,
    scenario_file: null,
    urdf_file: null,
    logged_placement: logged,
  };
  try {
    info.recording = fs
      .readdirSync(path.join(runDir, 'recording'))
      .filter((f) => f.endsWith('.csv'))
      .sort();
  } catch {
    // no recording folder: the page reports it
  }
  const file = scenarioFile(scenario, logged);
  let urdf = path.join(repoRoot, 'common/robot/toro.urdf');
  if (file) {
    info.scenario_file = path.relative(repoRoot, file);
    try {
      const doc = loadYaml(fs.readFileSync(file, 'utf8'));
      info.scene = (doc && doc.scene) || {};
      if (doc && typeof doc.urdf === 'string') urdf = path.resolve(path.dirname(file), doc.urdf);
    } catch (e) {
      info.scene_error = `${info.scenario_file}: ${e.message}`;
    }
  } else if (scenario) {
    info.scene_error = `scenario '${scenario}': no scenario file found`;
  }
  info.urdf_file = urdf;
  return info;
}

function send(res, status, type, body) {
  res.writeHead(status, { 'Content-Type': type, 'Cache-Control': 'no-store' });
  res.end(body);
}

function sendFile(req, res, file) {
  const stat = fs.statSync(file);
  if (!stat.isFile()) throw new HttpError(404, 'not a file');
  const type = contentTypes[path.extname(file).toLowerCase()] || 'application/octet-stream';
  res.writeHead(200, { 'Content-Type': type, 'Content-Length': stat.size, 'Cache-Control': 'no-store' });
  if (req.method === 'HEAD') {
    res.end();
    return;
  }
  fs.createReadStream(file).pipe(res);
}

/** The HTTP server of one run folder (not listening yet). */
export function createViewerServer(runDir) {
  const run = path.resolve(runDir);
  return http.createServer((req, res) => {
    try {
      if (req.method !== 'GET' && req.method !== 'HEAD') throw new HttpError(405, 'read-only server');
      // The raw path, not a URL parser's (that would resolve /run/%2e%2e/x to /x silently): a dot-dot
      // segment anywhere is refused.
      let p;
      try {
        p = decodeURIComponent(req.url.split('?')[0]);
      } catch {
        throw new HttpError(400, 'bad URL encoding');
      }
      if (p.split(/[\\/]+/).includes('..')) throw new HttpError(403, `path leaves its root: ${p}`);
      if (p === '/' || p === '/index.html') return sendFile(req, res, path.join(webRoot, 'index.html'));
      if (p === '/api/run.json') {
        const info = runInfo(run);
        delete info.urdf_file; // a local path: the page loads /robot/robot.urdf
        return send(res, 200, contentTypes['.json'], JSON.stringify(info));
      }
      if (p === '/favicon.ico') return send(res, 204, 'text/plain', '');
      const route = p.match(/^\/(app|modules|robot|run)\/(.*)$/);
      if (!route) throw new HttpError(404, `no route: ${p}`);
      const [, kind, rest] = route;
      if (kind === 'app') return sendFile(req, res, resolveInside(webRoot, rest));
      if (kind === 'run') return sendFile(req, res, resolveInside(run, rest));
      if (kind === 'robot') {
        const urdf = runInfo(run).urdf_file;
        if (rest === 'robot.urdf') return sendFile(req, res, urdf);
        return sendFile(req, res, resolveInside(path.dirname(urdf), rest));
      }
      const pkg = rest.split('/')[0];
      if (!servedPackages.has(pkg)) throw new HttpError(403, `package not served: ${pkg}`);
      return sendFile(req, res, resolveInside(path.join(modulesRoot, pkg), rest.slice(pkg.length + 1)));
    } catch (e) {
      const status = e instanceof HttpError ? e.status : 500;
      send(res, status, 'text/plain; charset=utf-8', `${status}: ${e.message}\n`);
    }
  });
}

/** Starts serving `runDir` on host:port (0 = any free port); resolves with { server, url }. */
export function serve(runDir, { host = '127.0.0.1', port = 0 } = {}) {
  return new Promise((resolve, reject) => {
    const server = createViewerServer(runDir);
    server.once('error', reject);
    server.listen(port, host, () => {
      const a = server.address();
      const h = a.family === 'IPv6' ? `[${a.address}]` : a.address;
      resolve({ server, url: `http://${h}:${a.port}/` });
    });
  });
}

function usage(msg) {
  if (msg) console.error(`toro_view: ${msg}`);
  console.error('usage: toro_view RUN_DIR [--port N (default 8765, 0 = any free)] [--host ADDR (default 127.0.0.1)]');
  process.exit(2);
}

async function main(argv) {
  let runDir = null;
  let port = 8765;
  let host = '127.0.0.1';
  for (let i = 0; i < argv.length; ++i) {
    const a = argv[i];
    if (a === '--port' || a === '--host') {
      if (i + 1 >= argv.length) usage(`${a} needs a value`);
      const v = argv[++i];
      if (a === '--host') host = v;
      else {
        port = Number(v);
        if (!Number.isInteger(port) || port < 0 || port > 65535) usage(`--port '${v}': not a port number`);
      }
    } else if (a === '-h' || a === '--help') usage();
    else if (a.startsWith('-')) usage(`unknown option '${a}'`);
    else if (runDir === null) runDir = a;
    else usage(`a second RUN_DIR '${a}'`);
  }
  if (runDir === null) usage('RUN_DIR missing');
  if (!fs.existsSync(path.join(runDir, 'recording', 'bridge.csv'))) {
    usage(`'${runDir}' is not a run folder (no recording/bridge.csv)`);
  }
  let s;
  try {
    s = await serve(runDir, { host, port });
  } catch (e) {
    if (e.code !== 'EADDRINUSE') throw e;
    console.error(`toro_view: port ${port} is in use, taking a free one`);
    s = await serve(runDir, { host, port: 0 });
  }
  console.log(`toro_view: serving ${path.resolve(runDir)}`);
  console.log(`toro_view: open ${s.url}  (Ctrl-C stops)`);
}

if (process.argv[1] && fs.realpathSync(process.argv[1]) === fileURLToPath(import.meta.url)) {
  main(process.argv.slice(2)).catch((e) => {
    console.error(`toro_view: ${e.message}`);
    process.exit(1);
  });
}
