// The dashboard's bird's-eye map in headless Debian Chromium (playwright-core, as ui_test.mjs).
// `p2cws serve` runs the demo live (vtest.avi in real time, its site and pipeline, the recorded
// OBU car) with the dashboard on; the test checks that
//   1. GET /api/map gives the site in metres: crosswalk cw1, the eastbound lane, the road, with
//      the polygon and centre-line the site file maps through its ground plane;
//   2. the map draws them where the documented transform puts them (k px per metre fitting the
//      geometry plus 10 m, x right, north up: a vertex with a larger y is higher on the screen);
//   3. while the car approaches, the map shows every pedestrian of the state it drew (one circle
//      per pedestrian with a position inside the map, at toMap(position_m)), the car as a
//      rectangle rotated by its compass heading, and each active conflict at its point in its
//      level's class;
//   4. SIGTERM stops the service (exit 0).
// Usage: P2CWS_BIN=build/p2cws P2CWS_SOURCE_DIR=. NODE_PATH=... node tests/dashboard/map_test.mjs [screenshot-dir]
import {spawn} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {check, finish, freePort, launchChromium, requireInputs, sleep} from './harness.mjs';

const bin = process.env.P2CWS_BIN;
const src = process.env.P2CWS_SOURCE_DIR;
if (!bin || !src) { console.error('P2CWS_BIN, P2CWS_SOURCE_DIR must be set'); process.exit(2); }
requireInputs([['demo video', process.env.P2CWS_DEMO_VIDEO_PATH], ['model', process.env.P2CWS_MODEL_PATH]]);
const near = (a, b, tol = 0.6) => Math.abs(a - b) <= tol;

const shots = process.argv[2] || null;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'p2cws-map-'));
const port = await freePort();
const site = path.join(src, 'sites', 'vtest.yaml');
fs.writeFileSync(path.join(dir, 'svc.yaml'), [
  'rsu_id: map-test', `source: {uri: ${process.env.P2CWS_DEMO_VIDEO_PATH || 'demo'}, realtime: true}`,
  `site: ${site}`, `pipeline: {config: ${site}}`,
  `vehicle_reports_file: ${path.join(src, 'sites', 'vtest-obu.jsonl')}`,
  'mqtt: {enabled: false}', `http: {port: ${port}, jpeg_rate_hz: 5}`,
  'runtime: {max_frames: 260}', `state_dir: ${path.join(dir, 'state')}`, ''].join('\n'));
const serve = spawn(bin, ['serve', '--config', path.join(dir, 'svc.yaml'), '--run-for', '120'],
                    {stdio: ['ignore', 'ignore', 'inherit']});
const exited = new Promise(res => serve.on('exit', code => res(code)));
const base = `http://127.0.0.1:${port}`;
for (let i = 0; i < 150; i++) { try { await fetch(base + '/healthz'); break; } catch { await sleep(100); } }

// 1. The map's geometry.
const map = await (await fetch(base + '/api/map')).json();
const cw = map.crosswalks.find(c => c.id === 'cw1');
check(map.crosswalks.length === 1 && cw && cw.polygon_m.length === 4, '/api/map: crosswalk cw1 with 4 vertices');
// polygon_px [640,170] (the first vertex) maps to about (8.99, 24.59) m through the site's plane.
check(cw && near(cw.polygon_m[0][0], 8.99, 0.05) && near(cw.polygon_m[0][1], 24.59, 0.05),
      `/api/map: cw1's first vertex in metres ${cw && JSON.stringify(cw.polygon_m[0])}`);
check(map.lanes.length === 1 && map.lanes[0].id === 'eastbound' && map.lanes[0].width_m === 3.5 &&
      map.lanes[0].centerline_m.length === 5, '/api/map: the eastbound lane, 3.5 m, 5 points');
check(map.roads.length === 1 && map.roads[0].id === 'campus-road', '/api/map: the campus road');
// The documented transform, computed here independently of the page.
const all = [...map.crosswalks.flatMap(c => c.polygon_m), ...map.roads.flatMap(r => r.polygon_m),
             ...map.lanes.flatMap(l => l.centerline_m)];
const x0 = Math.min(...all.map(p => p[0])) - 10, x1 = Math.max(...all.map(p => p[0])) + 10;
const y0 = Math.min(...all.map(p => p[1])) - 10, y1 = Math.max(...all.map(p => p[1])) + 10;
const k = Math.min(480 / (x1 - x0), 360 / (y1 - y0));
const toMap = p => [(p[0] - x0) * k, (y1 - p[1]) * k];

const browser = await launchChromium();
try {
  const page = await browser.newPage({viewport: {width: 1400, height: 1000}});
  await page.goto(base + '/');
  await page.locator('#map polygon.crosswalk[data-id="cw1"]').waitFor({timeout: 15000});
  check(await page.locator('#mapbox').isVisible(), 'the map section is shown');
  // 2. Static geometry where the transform puts it.
  const drawn = (await page.locator('#map polygon.crosswalk').getAttribute('points'))
      .split(' ').map(s => s.split(',').map(Number));
  const want = cw.polygon_m.map(toMap);
  check(drawn.length === 4 && drawn.every((p, i) => near(p[0], want[i][0]) && near(p[1], want[i][1])),
        `cw1 drawn at ${JSON.stringify(drawn)} (want ${JSON.stringify(want.map(p => p.map(v => +v.toFixed(1))))})`);
  // North up: cw1's far kerb (y 24.6-26.3 m) above its near kerb (y 9.2-9.7 m).
  check(drawn[0][1] < drawn[2][1] && drawn[1][1] < drawn[3][1], 'north is up (larger y, smaller screen y)');
  check(await page.locator('#map polyline.lane[data-id="eastbound"]').count() === 1 &&
        near(+(await page.locator('#map polyline.lane').getAttribute('stroke-width')), 3.5 * k, 0.1),
        'the lane drawn 3.5 m wide');
  if (shots) await page.screenshot({path: path.join(shots, 'map-empty.png')});

  // 3. Objects: snapshots of the drawing with the state it was drawn from — the first with the
  // car on the map, the first with a conflict (the demo's conflicts are about 8-16 s into the
  // video; the car enters the map's 54 m at about 12 s).
  const snap = () => page.evaluate(() => {
    const s = typeof lastState === "undefined" ? null : lastState;  // the page's global
    if (!s) return null;
    const veh = document.querySelector('#map rect.veh[data-id="obu-obu-1"]');
    return {state: s, veh: veh ? veh.getAttribute('transform') : null,
            peds: [...document.querySelectorAll('#map circle.ped')].map(c => [+c.dataset.id, +c.getAttribute('cx'), +c.getAttribute('cy')]),
            conflicts: [...document.querySelectorAll('#map path.conflict')].map(p => [p.dataset.id, p.getAttribute('class'), p.getAttribute('d')])};
  });
  let withCar = null, withConflict = null, withPeds = null;
  for (let i = 0; i < 140 && !(withCar && withConflict && withPeds); i++) {
    await sleep(200);
    const sn = await snap();
    if (!sn) continue;
    if (!withCar && sn.veh) withCar = sn;
    if (!withConflict && sn.conflicts.length) { withConflict = sn; if (shots) await page.screenshot({path: path.join(shots, 'map.png')}); }
    if (!withPeds && sn.peds.length >= 2) withPeds = sn;
  }
  const inside = p => p && p[0] >= x0 && p[0] <= x1 && p[1] >= y0 && p[1] <= y1;
  check(withPeds !== null, 'pedestrians appeared on the map');
  if (withPeds) {
    const peds = withPeds.state.pedestrians.filter(p => inside(p.position_m));
    check(peds.length === withPeds.peds.length,
          `one circle per pedestrian on the map (${withPeds.peds.length} drawn, ${peds.length} in the state)`);
    check(peds.every(p => { const d = withPeds.peds.find(q => q[0] === p.id); const w = toMap(p.position_m);
                            return d && near(d[1], w[0]) && near(d[2], w[1]); }),
          'each pedestrian at toMap(position_m)');
  }
  check(withCar !== null, 'the OBU car appeared on the map');
  if (withCar) {
    const car = withCar.state.vehicles.find(v => v.id === 'obu-obu-1');
    const m = /translate\(([-\d.]+),([-\d.]+)\) rotate\(([-\d.e]+)\)/.exec(withCar.veh);
    const w = car && toMap(car.position_m);
    check(car && m && near(+m[1], w[0], 0.1) && near(+m[2], w[1], 0.1) && near(+m[3], car.heading_deg, 0.01),
          `the car at its position, rotated by its heading ${car && car.heading_deg.toFixed(1)} deg (${withCar.veh})`);
    // The car drives east (compass 95-117 deg in vtest-obu.jsonl): its rectangle is turned clockwise.
    check(car && car.heading_deg > 80 && car.heading_deg < 130, 'the car heads east-south-east');
  }
  check(withConflict !== null, 'an active conflict appeared on the map');
  if (withConflict) {
    const active = withConflict.state.warnings.filter(x => inside(x.conflict && x.conflict.point_m));
    check(active.length === withConflict.conflicts.length && active.every(x => {
            const c = withConflict.conflicts.find(q => q[0] === x.conflict_id);
            const [u, v] = toMap(x.conflict.point_m);
            const d = c && /^M([-\d.]+),([-\d.]+)/.exec(c[2]);
            return c && c[1].split(' ').includes(x.level) && near(+d[1], u - 6) && near(+d[2], v - 6);
          }), `each active conflict at its point with its level (${JSON.stringify(withConflict.conflicts.map(c => c[1]))})`);
  }
} catch (e) {
  check(false, 'browser step threw: ' + e.message);
} finally {
  await browser.close();
}
// 4. Clean shutdown on SIGTERM.
serve.kill('SIGTERM');
const code = await Promise.race([exited, sleep(20000).then(() => 'timeout')]);
check(code === 0, 'serve exited 0 on SIGTERM (got ' + code + ')');
fs.rmSync(dir, {recursive: true, force: true});
finish();
