// The conflict history in headless Debian Chromium (playwright-core, as ui_test.mjs):
//   1. `p2cws serve` runs the demo offline (vtest.avi, its site and pipeline config, the
//      recorded OBU car, the first 170 frames: 3 conflicts) into a fresh conflict store, and
//      exits at the end of the source;
//   2. that run's own clips: every one of its conflicts reached warning, so each has its clip
//      (H.264 in MP4 under <store folder>/clips/, docs/ANALYTICS.md "Clips and privacy"), and
//      the earliest conflict's is the one played below;
//   3. a second `serve` (pipeline off, the demo looped in real time, the same store) serves the
//      dashboard: /history lists the demo's conflicts, a click on the one with the clip shows
//      its record and its <video> reaches readyState >= 2 with a duration > 0 (and plays); the
//      filters narrow the list;
//   4. /report renders: every <img>/<object> figure loaded (naturalWidth > 0);
//   5. SIGTERM stops the service (exit 0).
// Usage: P2CWS_BIN=build/p2cws P2CWS_SOURCE_DIR=. NODE_PATH=... node tests/dashboard/history_test.mjs [screenshot-dir]
import {spawn, spawnSync} from 'node:child_process';
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import {check, failures, finish, freePort, launchChromium, requireInputs, sleep} from './harness.mjs';

const bin = process.env.P2CWS_BIN;
const src = process.env.P2CWS_SOURCE_DIR;
if (!bin || !src) { console.error('P2CWS_BIN, P2CWS_SOURCE_DIR must be set'); process.exit(2); }
requireInputs([['demo video', process.env.P2CWS_DEMO_VIDEO_PATH], ['model', process.env.P2CWS_MODEL_PATH]]);

const shots = process.argv[2] || null;
const dir = fs.mkdtempSync(path.join(os.tmpdir(), 'p2cws-history-'));
const db = path.join(dir, 'conflicts.sqlite');
const common = ['rsu_id: hist', `site: ${src}/sites/vtest.yaml`, 'mqtt: {enabled: false}',
  `state_dir: ${path.join(dir, 'state')}`, `analytics: {db: ${db}}`];

// 1. Record the demo's conflicts.
fs.writeFileSync(path.join(dir, 'record.yaml'), [...common,
  'source: {uri: demo}', `pipeline: {config: ${src}/sites/vtest.yaml}`,
  `vehicle_reports_file: ${src}/sites/vtest-obu.jsonl`, `http: {port: ${await freePort()}}`,
  'runtime: {live: false, max_frames: 170}', ''].join('\n'));
const rec = spawnSync(bin, ['serve', '--config', path.join(dir, 'record.yaml')],
                      {encoding: 'utf8', timeout: 240000});
check(rec.status === 0, `the recording serve exited 0 (${rec.status}) ${rec.status === 0 ? '' : rec.stderr.slice(-2000)}`);


// 3. The dashboard on that store.
const port = await freePort();
fs.writeFileSync(path.join(dir, 'svc.yaml'), [...common,
  'source: {uri: demo, loop: true, realtime: true}', 'pipeline: {enabled: false}',
  `http: {port: ${port}}`, ''].join('\n'));
const serve = spawn(bin, ['serve', '--config', path.join(dir, 'svc.yaml'), '--run-for', '120'],
                    {stdio: ['ignore', 'pipe', 'inherit']});
serve.stdout.on('data', () => {});
const exited = new Promise(res => serve.on('exit', code => res(code)));
const base = `http://127.0.0.1:${port}`;
for (let i = 0; i < 100; i++) { try { await fetch(base + '/healthz'); break; } catch { await sleep(100); } }
const api = await (await fetch(base + '/api/conflicts')).json();
check(api.total === 3 && api.conflicts.length === 3, `/api/conflicts holds the demo's 3 conflicts (${api.total})`);
// 2. The run's own clips: one per conflict (all reached warning), files in <store>/clips/.
const withClip = (api.conflicts || []).filter(c => c.clip);
check(withClip.length === 3 && withClip.every(c => fs.existsSync(path.join(dir, c.clip))),
      `every conflict of the run has its clip file: ${JSON.stringify(withClip.map(c => c.clip))}`);
const earliest = withClip.reduce((a, c) => (a && a.start_unix_ms <= c.start_unix_ms ? a : c), null) || {};
const clipName = path.basename(earliest.clip || 'none.mp4');
const clipRow = `${earliest.rsu_id}/${earliest.conflict_id}`;

const browser = await launchChromium(['--autoplay-policy=no-user-gesture-required']);
try {
  const page = await browser.newPage({viewport: {width: 1400, height: 900}});
  const errors = [];
  // Every failed request but the browser's own favicon probe.
  page.on('response', r => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) errors.push(`${r.status()} ${r.url()}`); });
  await page.goto(base + '/history');
  await page.waitForFunction(() => document.querySelectorAll('#conflicts tbody tr').length === 3, null, {timeout: 15000});
  const rows = await page.locator('#conflicts tbody tr').allInnerTexts();
  check(rows.length === 3, '/history lists the 3 conflicts of the demo run');
  check(rows.every(r => /advisory|warning|imminent/.test(r)) && rows.some(r => r.includes('2026-')),
        'each row shows its start and level: ' + JSON.stringify(rows[0]));
  const row = page.locator(`#conflicts tbody tr[data-id="${clipRow}"]`);
  check(await row.count() === 1, `the conflict with the clip (${clipRow}) is listed`);
  await row.click();
  await page.locator('#record').waitFor({timeout: 5000});
  const record = await page.locator('#record').innerText();
  check(['rsu_id', 'conflict_id', 'max_level', 'min_ttc_s', 'pet_s', 'vehicle_speed_mps', 'point_x_m',
         'clip'].every(k => record.includes(k)) && record.includes('clips/' + clipName),
        'clicking the row shows its full record, the clip column included');
  const media = await page.waitForFunction(() => {
    const v = document.getElementById('clip');
    if (!v) return null;
    if (v.error) return {error: v.error.code + ' ' + v.error.message};
    return v.readyState >= 2 ? {readyState: v.readyState, duration: v.duration, width: v.videoWidth, src: v.currentSrc} : null;
  }, null, {timeout: 15000}).then(h => h.jsonValue()).catch(e => ({error: String(e)}));
  check(!media.error && media.readyState >= 2 && media.duration > 1 && media.width === 768,
        `the clip's <video> loaded its data: ${JSON.stringify(media)}`);
  const played = await page.evaluate(async () => {
    const v = document.getElementById('clip');
    await v.play(); await new Promise(r => setTimeout(r, 500));
    v.currentTime = 1.5;  // a seek: a Range request
    await new Promise(r => v.addEventListener('seeked', r, {once: true}));
    return {t: v.currentTime, paused: v.paused};
  });
  check(played.t >= 1.4, `the clip plays and seeks: ${JSON.stringify(played)}`);
  if (shots) await page.screenshot({path: path.join(shots, 'history.png')});
  // Filters: a crosswalk that does not exist lists nothing; a level filter only what reaches it.
  await page.fill('#crosswalk', 'no-such-crosswalk');
  await page.click('#apply');
  await page.waitForFunction(() => document.querySelectorAll('#conflicts tbody tr').length === 0, null, {timeout: 5000});
  check((await page.locator('#count').innerText()).startsWith('0 conflict'), 'a crosswalk filter with no match lists none');
  await page.fill('#crosswalk', '');
  const levels = api.conflicts.map(c => c.max_level);
  const imminent = levels.filter(l => l === 'imminent').length;
  await page.selectOption('#min_level', 'imminent');
  await page.click('#apply');
  await page.waitForFunction(n => document.querySelectorAll('#conflicts tbody tr').length === n &&
                               document.getElementById('count').textContent.startsWith(n + ' '), imminent, {timeout: 5000});
  check(true, `min_level imminent lists the ${imminent} imminent one(s) of ${JSON.stringify(levels)}`);

  // 4. The report page with its figures.
  await page.goto(base + '/report', {waitUntil: 'load'});
  const figs = await page.evaluate(() => [...document.querySelectorAll('img, object')].map(e => ({
    src: e.getAttribute('src') || e.getAttribute('data'),
    w: e.tagName === 'IMG' ? e.naturalWidth : (e.contentDocument ? 1 : 0)})));
  check(figs.length >= 6 && figs.every(f => f.w > 0),
        `/report renders all its ${figs.length} figures: ${JSON.stringify(figs.filter(f => !(f.w > 0)))}`);
  check(figs.some(f => /heatmap_hist_main_.*\.png/.test(f.src)), 'the heatmaps are among them');
  const clipLink = await page.locator('a', {hasText: 'clip'}).first().getAttribute('href').catch(() => null);
  check(withClip.some(c => clipLink === '/clips/' + path.basename(c.clip)),
        `the report links a conflict's clip to /clips/ (${clipLink})`);
  if (shots) await page.screenshot({path: path.join(shots, 'report.png'), fullPage: true});
  check(errors.length === 0, 'no request failed: ' + JSON.stringify(errors));
} finally {
  await browser.close();
  serve.kill('SIGTERM');
}
const code = await Promise.race([exited, sleep(15000).then(() => 'timeout')]);
check(code === 0, `SIGTERM: serve exited ${code}`);
if (failures() === 0) fs.rmSync(dir, {recursive: true, force: true});
finish(failures() ? ' (files in ' + dir + ')' : '');
