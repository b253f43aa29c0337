// End-to-end dashboard test in headless Debian Chromium, driven by playwright-core (installed by
// scripts/setup.sh into the cache; NODE_PATH points there). It starts `p2cws serve` on the demo
// video with the pipeline off and a scripted warning, then checks that
//   1. the warning appears on the live page (conflict id, level, pedestrian),
//   2. a polygon drawn in the site editor lands in the saved site YAML, with the clicked pixels,
//   3. an invalid (self-intersecting) polygon is refused with LoadSite's message and the file
//      is left as it was,
//   4. saving without the token is refused with a message naming the token file; with the
//      token pasted into the editor's field it saves,
//   5. a page on another origin (its own server, another port) POSTing no-cors text/plain,
//      a text/plain form and a CORS JSON request changes nothing in the site file,
//   6. a DNS-rebound name (Chromium's host resolver maps evil.test to 127.0.0.1) gets 421 for
//      the pages and the raw frame,
//   7. SIGTERM stops the service cleanly (exit 0).
// Usage: P2CWS_BIN=build/p2cws NODE_PATH=... node tests/dashboard/ui_test.mjs [screenshot-dir]
import {spawn} from 'node:child_process';
import fs from 'node:fs';
import http from 'node:http';
import os from 'node:os';
import path from 'node:path';
import {check, finish, freePort, launchChromium, requireInputs, sleep} from './harness.mjs';

const bin = process.env.P2CWS_BIN;
if (!bin) { console.error('P2CWS_BIN not set'); process.exit(2); }
// The camera is the demo video (`uri: demo`).
requireInputs([['demo video', process.env.P2CWS_DEMO_VIDEO_PATH]]);

const shots = process.argv[2] || null;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'p2cws-ui-'));
const sitePath = path.join(dir, 'site.yaml');
fs.writeFileSync(sitePath, [
  'name: ui-test', 'image_size_px: [768, 576]', 'crosswalks:', '  - id: cw1',
  '    entrance_px: [[310, 330], [420, 325]]', ''].join('\n'));
fs.writeFileSync(path.join(dir, 'warn.jsonl'), JSON.stringify({
  t_s: 0.3, conflict_id: 'cw1-p3-v9', kind: 'new', level: 'imminent', crosswalk_id: 'cw1',
  pedestrian_id: 3, vehicle_id: 'obu-9', time_to_conflict_s: 1.4, p_crossing: 0.92}) + '\n' +
  // Re-issued every 0.5 s (an engine re-issues at 10 Hz) so it stays valid while the page loads.
  Array.from({length: 120}, (_, i) => JSON.stringify({t_s: 0.5 + 0.5 * i, conflict_id: 'cw1-p3-v9',
    kind: 'update', level: 'imminent', crosswalk_id: 'cw1', pedestrian_id: 3, vehicle_id: 'obu-9',
    time_to_conflict_s: 1.4, p_crossing: 0.92})).join('\n') + '\n');
const port = await freePort();
fs.writeFileSync(path.join(dir, 'svc.yaml'), [
  'rsu_id: ui-test', 'source: {uri: demo, loop: true, realtime: true}', `site: ${sitePath}`,
  'pipeline: {enabled: false}', 'mqtt: {enabled: false}', `http: {port: ${port}, jpeg_rate_hz: 5}`,
  `state_dir: ${path.join(dir, 'state')}`,
  `scripted_warnings: ${path.join(dir, 'warn.jsonl')}`, ''].join('\n'));

const serve = spawn(bin, ['serve', '--config', path.join(dir, 'svc.yaml'), '--run-for', '120'],
                    {stdio: ['ignore', 'pipe', 'inherit']});
let serveOut = '';
serve.stdout.on('data', d => serveOut += d);
const exited = new Promise(res => serve.on('exit', code => res(code)));
const base = `http://127.0.0.1:${port}`;
for (let i = 0; i < 100; i++) { try { await fetch(base + '/healthz'); break; } catch { await sleep(100); } }
const tokenFile = path.join(dir, 'state', 'dashboard.token');
const token = fs.existsSync(tokenFile) ? fs.readFileSync(tokenFile, 'utf8').trim() : '';
check(token.length === 64 && (fs.statSync(tokenFile).mode & 0o777) === 0o600,
      'the token file was created with 64 hex characters, mode 0600');

// The attacker: a page on another origin (another port, mapped name attacker.test).
const wipe = '{"crosswalks":null,"lanes":null}';
const evilPort = await freePort();
const evil = http.createServer((req, res) => {
  res.writeHead(200, {'Content-Type': 'text/html'});
  res.end(`<!doctype html><body><form id="f" method="POST" enctype="text/plain"
    action="${base}/api/site"><input name='{"crosswalks":null,"x":"' value='"}'></form>
    <iframe name="sink"></iframe><script>
    window.done = (async () => {
      const out = [];
      try { await fetch('${base}/api/site', {method: 'POST', mode: 'no-cors',
              headers: {'Content-Type': 'text/plain'}, body: '${wipe}'}); out.push('no-cors sent'); }
      catch (e) { out.push('no-cors: ' + e); }
      try { await fetch('${base}/api/site', {method: 'POST', headers: {'Content-Type': 'application/json'},
              body: '${wipe}'}); out.push('cors json sent'); }
      catch (e) { out.push('cors json blocked'); }
      document.getElementById('f').target = 'sink'; document.getElementById('f').submit();
      return out;
    })();</script></body>`);
});
await new Promise(r => evil.listen(evilPort, '127.0.0.1', r));

// DNS rebinding without DNS: these names resolve to the unit.
const browser = await launchChromium(['--host-resolver-rules=MAP evil.test 127.0.0.1, MAP attacker.test 127.0.0.1']);
try {
  const page = await browser.newPage({viewport: {width: 1400, height: 900}});
  // 1. The live page shows the scripted warning.
  await page.goto(base + '/');
  const row = page.locator('#warnings tbody tr', {hasText: 'cw1-p3-v9'});
  await row.first().waitFor({timeout: 15000});
  const text = await row.first().innerText();
  check(text.includes('imminent'), 'warning row shows level imminent: ' + JSON.stringify(text));
  check(text.includes('obu-9') && text.includes('0.92'), 'warning row shows vehicle and P(crossing)');
  await page.locator('#status.ok').waitFor({timeout: 10000});
  check(true, 'health shown as healthy');
  await page.waitForFunction(() => document.getElementById('view').naturalWidth === 768, null, {timeout: 10000});
  check(true, 'annotated view loaded (768 px wide)');
  if (shots) await page.screenshot({path: path.join(shots, 'dashboard.png')});
  // A site without a ground plane has no metres: no map (/api/map 404, the section hidden).
  check((await fetch(base + '/api/map')).status === 404 && !(await page.locator('#mapbox').isVisible()),
        'no bird\'s-eye map without a ground plane');

  // 2. Draw a region polygon in the editor and save it.
  await page.goto(base + '/editor');
  await page.locator('#status', {hasText: 'loaded'}).waitFor({timeout: 10000});
  await page.check('#tool-polygon');
  await page.selectOption('#target', 'region');
  await page.fill('#region-label', 'grass');
  await page.fill('#region-ade20k', '9');
  // The centre of image pixel (u, v) on the page: inside the canvas' 1 px border, scaled.
  const box = await page.locator('#canvas').boundingBox();
  const inner = await page.evaluate(() => { const c = document.getElementById('canvas');
    return {l: c.clientLeft, t: c.clientTop, w: c.clientWidth, h: c.clientHeight}; });
  const click = (u, v) => page.mouse.click(box.x + inner.l + (u + 0.5) * inner.w / 768,
                                           box.y + inner.t + (v + 0.5) * inner.h / 576);
  for (const [u, v] of [[100, 420], [300, 420], [300, 520], [100, 520]]) await click(u, v);
  await page.click('#close-polygon');
  // Without the token: refused, and the message says where the token is.
  await page.fill('#token', '');
  await page.click('#save');
  await page.locator('#status.err').waitFor({timeout: 10000});
  const noToken = await page.locator('#status').innerText();
  check(noToken.includes('dashboard.token') && noToken.includes('Authorization'),
        'save without the token refused, naming the token file: ' + JSON.stringify(noToken));
  check(!fs.readFileSync(sitePath, 'utf8').includes('grass'), 'nothing saved without the token');
  await page.fill('#token', token);
  await page.click('#save');
  await page.locator('#status', {hasText: 'saved'}).waitFor({timeout: 10000});
  const saved = fs.readFileSync(sitePath, 'utf8');
  if (process.env.UI_DEBUG) console.log(saved);
  check(/label:\s*grass/.test(saved) && /ade20k:\s*9/.test(saved), 'saved YAML has the region label and class');
  check(['[100, 420]', '[300, 420]', '[300, 520]', '[100, 520]'].every(p => saved.includes(p)),
        'saved YAML has the clicked vertices in image pixels');
  check(saved.includes('cw1') && saved.includes('name: ui-test'), 'other keys kept');
  if (shots) await page.screenshot({path: path.join(shots, 'editor.png')});

  // 3. A bow-tie road is refused with the validator's message; the file is unchanged.
  await page.selectOption('#target', 'road');
  await page.fill('#road-id', 'bad');
  for (const [u, v] of [[400, 100], [600, 300], [600, 100], [400, 300]]) await click(u, v);
  await page.click('#close-polygon');
  await page.click('#save');
  await page.locator('#status.err').waitFor({timeout: 10000});
  const err = await page.locator('#status').innerText();
  check(err.includes('roads[0].polygon_px') && err.includes('self-intersecting'),
        'invalid polygon refused with the key named: ' + JSON.stringify(err));
  check(fs.readFileSync(sitePath, 'utf8') === saved, 'site file unchanged after the refused save');

  // 5. A page on another origin tries to wipe the site three ways; nothing changes.
  const attacker = await browser.newPage();
  await attacker.goto(`http://attacker.test:${evilPort}/`);
  const tried = await attacker.evaluate(() => window.done);
  await sleep(1000);  // the form submission
  check(fs.readFileSync(sitePath, 'utf8') === saved,
        'cross-origin POSTs (' + tried.join(', ') + ', text/plain form) left the site unchanged');
  await attacker.close();

  // 6. A DNS-rebound name reaches nothing.
  const rebound = `http://evil.test:${port}`;
  for (const p of ['/editor', '/frame.jpg?raw=1', '/api/site']) {
    const r = await page.goto(rebound + p);
    check(r.status() === 421, `Host evil.test gets 421 for ${p} (got ${r.status()})`);
  }
} catch (e) {
  check(false, 'browser step threw: ' + e.message);
} finally {
  await browser.close();
}

evil.close();
// 7. Clean shutdown on SIGTERM.
serve.kill('SIGTERM');
const code = await Promise.race([exited, sleep(15000).then(() => 'timeout')]);
check(code === 0, 'serve exited 0 on SIGTERM (got ' + code + ')');
try { check(JSON.parse(serveOut).stop_reason === 'signal', 'summary says stopped by signal'); }
catch { check(false, 'serve printed a JSON summary'); }
fs.rmSync(dir, {recursive: true, force: true});
finish();
