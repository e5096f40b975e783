// The run's recordings as the page uses them: CSV parsing, the joins by tick, the stand-up timeline.
// No DOM and no three.js here, so node's test runner checks it (test/data.test.mjs).

/** A parsed CSV: `names` (header), `cols` (one Float64Array per column), `col(name)` (undefined if absent). */
export function parseCsv(text, what = 'csv') {
  const lines = text.split('\n');
  if (lines.length === 0 || lines[0].trim() === '') throw new Error(`${what}: empty file (no header)`);
  const names = lines[0].trim().split(',');
  let n = lines.length - 1;
  while (n > 0 && lines[n].trim() === '') --n; // trailing newline(s)
  const cols = names.map(() => new Float64Array(n));
  let rows = 0;
  for (let i = 1; i <= n; ++i) {
    const cells = lines[i].split(',');
    // A run that was stopped hard can end in a partial line: it is dropped, the rest is kept.
    if (cells.length !== names.length) {
      if (i === n) break;
      throw new Error(`${what}: line ${i + 1} has ${cells.length} fields, the header ${names.length}`);
    }
    for (let c = 0; c < names.length; ++c) cols[c][rows] = Number(cells[c]);
    ++rows;
  }
  const trimmed = cols.map((a) => (rows === n ? a : a.slice(0, rows)));
  const index = new Map(names.map((nm, c) => [nm, c]));
  return {
    names,
    cols: trimmed,
    rows,
    col(name) {
      const c = index.get(name);
      return c === undefined ? undefined : trimmed[c];
    },
  };
}

/**
 * For each tick of `ticks`, the row of `table` with the same tick (-1 where it has none). The recordings
 * of one run share the bridge's tick numbering (on the CAN path the drive emulator labels its rows with
 * the bridge cycle whose SYNC started the step).
 */
export function joinByTick(ticks, table) {
  const rowOf = new Map();
  const t = table.col('tick');
  for (let i = 0; i < table.rows; ++i) rowOf.set(t[i], i);
  const out = new Int32Array(ticks.length);
  for (let i = 0; i < ticks.length; ++i) {
    const r = rowOf.get(ticks[i]);
    out[i] = r === undefined ? -1 : r;
  }
  return out;
}

/** Index of the last sample with time <= t (0 before the first); `times` ascending. */
export function indexAtTime(times, t) {
  let lo = 0;
  let hi = times.length - 1;
  if (hi < 0 || t <= times[0]) return 0;
  if (t >= times[hi]) return hi;
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid;
    else hi = mid;
  }
  return lo;
}

export const PHASES = ['idle', 'hold', 'push', 'rise', 'standing', 'abort']; // dcm_planner's Phase
// planner.csv's causes (dcm_planner SwitchCause / DetachCause; the timeout is kept apart there).
export const SWITCH_CAUSES = ['not reached', 'DCM condition (17)', 'fixed time', 'push timeout'];
export const DETACH_CAUSES = ['not yet', 'arm singularity', 'switch'];
export const CONTACTS = ['r_sole', 'l_sole', 'r_hand', 'l_hand'];

/**
 * The phase timeline from planner.csv: contiguous segments {phase, t0, t1} and the events of the stand-up
 * (command, switch, detach, standing) at the times the planner recorded (its last row: -1 = not reached).
 */
export function phaseTimeline(planner, tEnd) {
  const segments = [];
  const events = [];
  if (!planner || planner.rows === 0) return { segments, events };
  const time = planner.col('time');
  const phase = planner.col('phase');
  let start = 0;
  for (let i = 1; i <= planner.rows; ++i) {
    if (i === planner.rows || phase[i] !== phase[start]) {
      const t1 = i === planner.rows ? Math.max(tEnd, time[i - 1]) : time[i];
      segments.push({ phase: PHASES[phase[start]] || `phase ${phase[start]}`, t0: time[start], t1 });
      start = i;
    }
  }
  const last = planner.rows - 1;
  const at = (name) => {
    const c = planner.col(name);
    return c && c[last] >= 0 ? c[last] : null;
  };
  const cause = (name, list) => {
    const c = planner.col(name);
    return c ? list[c[last]] || `cause ${c[last]}` : null;
  };
  if (at('command_time') !== null) events.push({ kind: 'command', t: at('command_time'), label: 'stand-up commanded' });
  if (at('switch_time') !== null) {
    events.push({ kind: 'switch', t: at('switch_time'), label: `switch: ${cause('switch_cause', SWITCH_CAUSES)}` });
  }
  if (at('detach_time') !== null) {
    events.push({ kind: 'detach', t: at('detach_time'), label: `hands detach: ${cause('detach_cause', DETACH_CAUSES)}` });
  }
  if (at('standing_time') !== null) events.push({ kind: 'standing', t: at('standing_time'), label: 'standing' });
  return { segments, events };
}

/**
 * Assembles the replay from the parsed recordings (`tables`: file name -> parsed CSV; bridge.csv required).
 * The timeline is bridge.csv's (the robot's state per tick); every other file is joined to it by tick.
 * The base pose: the simulator's ground truth (bridge.csv gt_base_*, or on the CAN path the drive
 * emulator's ground_truth.csv), else the estimator's base position (orientation then not recorded).
 */
export function buildReplay(tables) {
  const bridge = tables['bridge.csv'];
  if (!bridge) throw new Error('recording/bridge.csv missing: not a run folder');
  const ticks = bridge.col('tick');
  const time = bridge.col('time');
  if (!ticks || !time) throw new Error('bridge.csv: no tick/time columns');
  if (bridge.rows === 0) throw new Error('bridge.csv: no rows');
  const jointNames = bridge.names.filter((n) => n.startsWith('q_')).map((n) => n.slice(2));
  const q = jointNames.map((j) => bridge.col(`q_${j}`));

  // A column of table `file` sampled on the bridge's ticks (NaN where the table has no such tick).
  const joins = {};
  const joined = (file, name) => {
    const t = tables[file];
    if (!t || !t.col(name)) return null;
    if (!joins[file]) joins[file] = joinByTick(ticks, t);
    const rows = joins[file];
    const src = t.col(name);
    const out = new Float64Array(ticks.length);
    for (let i = 0; i < ticks.length; ++i) out[i] = rows[i] < 0 ? NaN : src[rows[i]];
    return out;
  };
  const vec = (file, prefix, axes = ['x', 'y', 'z']) => {
    const cs = axes.map((a) => (file === 'bridge.csv' ? bridge.col(prefix + a) : joined(file, prefix + a)));
    return cs.every((c) => c) ? cs : null;
  };

  const baseSources = [];
  const gtFile = bridge.col('gt_base_x') ? 'bridge.csv' : tables['ground_truth.csv'] ? 'ground_truth.csv' : null;
  if (gtFile) {
    const pos = vec(gtFile, 'gt_base_');
    const quat = vec(gtFile, 'gt_base_q', ['x', 'y', 'z', 'w']);
    if (pos && quat) {
      baseSources.push({
        id: 'truth',
        label:
          gtFile === 'bridge.csv'
            ? 'simulator ground truth (bridge.csv gt_base_*)'
            : "drive emulator's ground truth (ground_truth.csv, joined by tick)",
        pos,
        quat,
      });
    }
  }
  const estPos = holdValid(vec('estimator.csv', 'base_'), joined('estimator.csv', 'valid'));
  if (estPos) {
    baseSources.push({
      id: 'estimate',
      label:
        "estimator's base position (estimator.csv; held where it had no valid estimate); orientation not " +
        'recorded: the right sole is drawn flat with zero yaw',
      pos: estPos,
      quat: null,
    });
  }

  const contacts = {};
  for (const c of CONTACTS) {
    contacts[c] = {
      active: bridge.col(`${c}_contact`) || null,
      world: gtFile ? vec(gtFile, `gt_${c}_f`) : null, // environment on robot, world axes
      local: vec('bridge.csv', `${c}_f`), // measured, contact (sensor) frame
    };
  }

  const est = tables['estimator.csv'];
  const valid = est ? joined('estimator.csv', 'valid') : null;
  const markers = {
    com: vec('estimator.csv', 'com_'),
    dcm: vec('estimator.csv', 'dcm_'),
    vrp: vec('estimator.csv', 'vrp_'),
    true_com: gtFile ? vec(gtFile, 'gt_com_') : null, // the ground truth: bridge.csv's or the emulator's
    valid,
  };
  const tEnd = time[time.length - 1];
  return {
    rows: bridge.rows,
    ticks,
    time,
    t0: time[0],
    tEnd,
    jointNames,
    q,
    baseSources,
    contacts,
    markers,
    safeReason: bridge.col('safe_reason'),
    timeline: phaseTimeline(tables['planner.csv'], tEnd),
    planner: tables['planner.csv'] || null,
  };
}

/**
 * The series with the rows where `valid` is 0 or missing replaced by the last valid row (the rows before
 * the first valid one by that one): the estimator records zeros until its first estimate. All NaN when
 * no row is valid; `series` unchanged without a validity column.
 */
export function holdValid(series, valid) {
  if (!series || !valid) return series;
  const first = valid.findIndex((v) => v === 1);
  return series.map((s) => {
    const out = new Float64Array(s.length);
    let last = first < 0 ? NaN : s[first];
    for (let i = 0; i < s.length; ++i) {
      if (valid[i] === 1) last = s[i];
      out[i] = last;
    }
    return out;
  });
}

/** Every `step`-th sample (and the last) of each series: the charts need ~2000 points, not 6000. */
export function decimate(time, series, maxPoints = 2000) {
  const step = Math.max(1, Math.ceil(time.length / maxPoints));
  const idx = [];
  for (let i = 0; i < time.length; i += step) idx.push(i);
  if (idx[idx.length - 1] !== time.length - 1) idx.push(time.length - 1);
  const pick = (a) => (a ? idx.map((i) => (Number.isFinite(a[i]) ? a[i] : null)) : idx.map(() => null));
  return [pick(time), ...series.map(pick)];
}
