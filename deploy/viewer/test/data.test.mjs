// Unit tests of the page's data layer (web/data.js): node --test test/data.test.mjs
import assert from 'node:assert/strict';
import test from 'node:test';
import { parseCsv, joinByTick, indexAtTime, phaseTimeline, buildReplay, decimate, holdValid } from '../web/data.js';

const csv = (header, rows) => `${header.join(',')}\n${rows.map((r) => r.join(',')).join('\n')}\n`;

test('parseCsv reads columns by name and drops a partial last line', () => {
  const t = parseCsv('tick,time,x\n0,0,1.5\n1,0.001,-2e-3\n2,0.0', 'x.csv');
  assert.deepEqual(t.names, ['tick', 'time', 'x']);
  assert.equal(t.rows, 2);
  assert.deepEqual([...t.col('x')], [1.5, -0.002]);
  assert.equal(t.col('nope'), undefined);
});

test('parseCsv names the file and line of a malformed row', () => {
  assert.throws(() => parseCsv('a,b\n1,2\n3\n4,5\n', 'recording/p.csv'), /recording\/p\.csv: line 3 has 1 fields/);
  assert.throws(() => parseCsv('', 'recording/e.csv'), /recording\/e\.csv: empty file/);
});

test('joinByTick maps ticks to rows and marks the missing ones', () => {
  const t = parseCsv(csv(['tick', 'v'], [[2, 20], [3, 30], [5, 50]]));
  assert.deepEqual([...joinByTick(Float64Array.from([1, 2, 3, 4, 5]), t)], [-1, 0, 1, -1, 2]);
});

test('indexAtTime is the last sample at or before t, clamped', () => {
  const times = Float64Array.from([0, 0.001, 0.002, 0.004]);
  assert.equal(indexAtTime(times, -1), 0);
  assert.equal(indexAtTime(times, 0.0015), 1);
  assert.equal(indexAtTime(times, 0.002), 2);
  assert.equal(indexAtTime(times, 0.0039), 2);
  assert.equal(indexAtTime(times, 9), 3);
});

const plannerHeader = ['tick', 'time', 'phase', 'command_time', 'switch_time', 'switch_cause', 'detach_time', 'detach_cause', 'standing_time'];

test('phaseTimeline: segments per phase and the events of the last row', () => {
  const p = parseCsv(
    csv(plannerHeader, [
      [0, 0.0, 1, -1, -1, 0, -1, 0, -1],
      [1, 0.1, 2, 0.1, -1, 0, -1, 0, -1],
      [2, 0.2, 2, 0.1, -1, 0, -1, 0, -1],
      [3, 0.3, 3, 0.1, 0.3, 1, 0.3, 2, -1],
      [4, 0.4, 4, 0.1, 0.3, 1, 0.3, 2, 0.4],
    ]),
  );
  const { segments, events } = phaseTimeline(p, 0.5);
  assert.deepEqual(
    segments.map((s) => [s.phase, s.t0, s.t1]),
    [
      ['hold', 0, 0.1],
      ['push', 0.1, 0.3],
      ['rise', 0.3, 0.4],
      ['standing', 0.4, 0.5],
    ],
  );
  assert.deepEqual(
    events.map((e) => [e.kind, e.t, e.label]),
    [
      ['command', 0.1, 'stand-up commanded'],
      ['switch', 0.3, 'switch: DCM condition (17)'],
      ['detach', 0.3, 'hands detach: switch'],
      ['standing', 0.4, 'standing'],
    ],
  );
});

test('phaseTimeline: a push that timed out and no detach', () => {
  const p = parseCsv(csv(plannerHeader, [[0, 0, 2, 0.1, -1, 0, -1, 0, -1], [1, 1, 1, 0.1, 1.0, 3, -1, 0, -1]]));
  const { events } = phaseTimeline(p, 1);
  assert.deepEqual(events.map((e) => e.label), ['stand-up commanded', 'switch: push timeout']);
});

const joints = ['a', 'b'];
const bridgeBase = ['tick', 'time', 'safe_reason', ...joints.map((j) => `q_${j}`), 'r_sole_fx', 'r_sole_fy', 'r_sole_fz', 'r_sole_contact'];
const gtCols = ['gt_base_x', 'gt_base_y', 'gt_base_z', 'gt_base_qx', 'gt_base_qy', 'gt_base_qz', 'gt_base_qw', 'gt_r_sole_fx', 'gt_r_sole_fy', 'gt_r_sole_fz'];
const estHeader = ['tick', 'time', 'valid', 'com_x', 'com_y', 'com_z', 'dcm_x', 'dcm_y', 'dcm_z', 'vrp_x', 'vrp_y', 'vrp_z', 'base_x', 'base_y', 'base_z'];

test('buildReplay on a sim run: joints, ground-truth base pose and world forces from bridge.csv', () => {
  const bridge = parseCsv(
    csv(
      [...bridgeBase, ...gtCols],
      [
        [0, 0, 0, 0.1, 0.2, 1, 2, 3, 1, 0.5, 0, 0.9, 0, 0, 0, 1, 7, 8, 9],
        [1, 0.001, 0, 0.3, 0.4, 1, 2, 3, 1, 0.6, 0, 0.9, 0, 0, 0, 1, 7, 8, 9],
      ],
    ),
  );
  const est = parseCsv(csv(estHeader, [[1, 0.001, 1, 0.1, 0, 0.8, 0.2, 0, 0.8, 0.3, 0, 0.8, 0.5, 0, 0.9]]));
  const r = buildReplay({ 'bridge.csv': bridge, 'estimator.csv': est });
  assert.deepEqual(r.jointNames, joints);
  assert.deepEqual([...r.q[1]], [0.2, 0.4]);
  assert.deepEqual(r.baseSources.map((b) => b.id), ['truth', 'estimate']);
  assert.match(r.baseSources[0].label, /bridge\.csv/);
  assert.deepEqual([...r.baseSources[0].pos[0]], [0.5, 0.6]);
  assert.deepEqual([...r.contacts.r_sole.world[2]], [9, 9]);
  assert.deepEqual([...r.contacts.r_sole.local[0]], [1, 1]);
  // The estimator has no row for tick 0: NaN there, its values at tick 1.
  assert.ok(Number.isNaN(r.markers.dcm[0][0]));
  assert.equal(r.markers.dcm[0][1], 0.2);
  assert.equal(r.markers.valid[1], 1);
});

test('buildReplay on a CAN run: the base pose from ground_truth.csv joined by tick, else the estimator', () => {
  const bridge = parseCsv(csv(bridgeBase, [[1, 0.001, 0, 0, 0, 1, 2, 3, 1], [2, 0.002, 0, 0, 0, 1, 2, 3, 1]]));
  const gt = parseCsv(
    csv(['tick', 'time', ...gtCols], [[0, 0.001, 0.1, 0, 0.8, 0, 0, 0, 1, 0, 0, 5], [2, 0.003, 0.3, 0, 0.8, 0, 0, 0, 1, 0, 0, 6]]),
  );
  const est = parseCsv(csv(estHeader, [[1, 0.001, 1, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0.11, 0, 0.79]]));
  const r = buildReplay({ 'bridge.csv': bridge, 'ground_truth.csv': gt, 'estimator.csv': est });
  assert.deepEqual(r.baseSources.map((b) => b.id), ['truth', 'estimate']);
  assert.match(r.baseSources[0].label, /ground_truth\.csv/);
  assert.ok(Number.isNaN(r.baseSources[0].pos[0][0])); // tick 1: the emulator has no row
  assert.equal(r.baseSources[0].pos[0][1], 0.3); // tick 2
  assert.equal(r.contacts.r_sole.world[2][1], 6);
  const noGt = buildReplay({ 'bridge.csv': bridge, 'estimator.csv': est });
  assert.deepEqual(noGt.baseSources.map((b) => b.id), ['estimate']);
  assert.equal(noGt.baseSources[0].quat, null);
  assert.match(noGt.baseSources[0].label, /orientation not recorded/);
  assert.equal(noGt.contacts.r_sole.world, null);
  // No truth file, no true-CoM marker (estimator.csv carries the estimate only).
  assert.equal(noGt.markers.true_com, null);
});

test('buildReplay: the true-CoM marker is the ground truth of bridge.csv, never the estimate', () => {
  const cols = [...bridgeBase, ...gtCols, 'gt_com_x', 'gt_com_y', 'gt_com_z'];
  const row = (k) => [k, 0.001 * k, 0, 0, 0, 1, 2, 3, 1, 0, 0, 0.9, 0, 0, 0, 1, 7, 8, 9, 0.25 + k, 0.01, 0.8];
  const bridge = parseCsv(csv(cols, [row(0), row(1)]));
  const est = parseCsv(csv(estHeader, [[1, 0.001, 1, 0.1, 0, 0.7, 0, 0, 0, 0, 0, 0, 0, 0, 0.9]]));
  const r = buildReplay({ 'bridge.csv': bridge, 'estimator.csv': est });
  assert.deepEqual([...r.markers.true_com[0]], [0.25, 1.25]);
  assert.deepEqual([...r.markers.true_com[2]], [0.8, 0.8]);
  assert.ok(Number.isNaN(r.markers.com[0][0])); // the estimate: no row for tick 0
  assert.equal(r.markers.com[0][1], 0.1);
});

test('buildReplay refuses a folder without bridge.csv', () => {
  assert.throws(() => buildReplay({}), /bridge\.csv missing/);
});

test('decimate keeps the last sample and blanks non-finite values', () => {
  const time = Float64Array.from({ length: 10 }, (_, i) => i);
  const [t, y] = decimate(time, [Float64Array.from({ length: 10 }, (_, i) => (i === 4 ? NaN : i * 2))], 4);
  assert.deepEqual(t, [0, 3, 6, 9]);
  assert.deepEqual(y, [0, 6, 12, 18]);
  const [, z] = decimate(time, [Float64Array.from({ length: 10 }, (_, i) => (i === 3 ? NaN : i))], 4);
  assert.equal(z[1], null);
});

test('holdValid back-fills before the first valid row and holds the last one after', () => {
  const [x] = holdValid([Float64Array.from([0, 0, 3, 4, 0, 6])], Float64Array.from([0, 0, 1, 1, 0, 1]));
  assert.deepEqual([...x], [3, 3, 3, 4, 4, 6]);
  const [y] = holdValid([Float64Array.from([1, 2])], Float64Array.from([0, NaN]));
  assert.ok(y.every(Number.isNaN));
});
