// Which clip files play in headless Debian Chromium: each file given is served from a local
// HTTP server (with Range support, as the dashboard's /clips/) and loaded into a <video>; it
// plays when it reaches readyState >= 2 (HAVE_CURRENT_DATA, "loadeddata") with a finite
// duration > 0 within 10 s. One line per file: PLAYS / FAILS with readyState, duration and
// the media error code. Exit status: the number of files that do not play.
// Usage: NODE_PATH=... node tests/dashboard/codec_probe.mjs FILE...
import fs from 'node:fs';
import http from 'node:http';
import path from 'node:path';
import {createRequire} from 'node:module';

const require = createRequire(import.meta.url);
const {chromium} = require('playwright-core');
const files = process.argv.slice(2);
const types = {'.mp4': 'video/mp4', '.webm': 'video/webm'};

const server = http.createServer((req, res) => {
  const name = decodeURIComponent(req.url.slice(1));
  const file = files.find(f => path.basename(f) === name);
  if (!file) { res.writeHead(name === 'page' ? 200 : 404, {'Content-Type': 'text/html'}); res.end('<!doctype html><body></body>'); return; }
  const data = fs.readFileSync(file);
  const type = types[path.extname(file)] || 'application/octet-stream';
  const m = /^bytes=(\d*)-(\d*)$/.exec(req.headers.range || '');
  if (m) {
    const start = m[1] === '' ? data.length - Number(m[2]) : Number(m[1]);
    const end = m[1] !== '' && m[2] !== '' ? Math.min(Number(m[2]), data.length - 1) : data.length - 1;
    res.writeHead(206, {'Content-Type': type, 'Accept-Ranges': 'bytes',
                        'Content-Range': `bytes ${start}-${end}/${data.length}`, 'Content-Length': end - start + 1});
    res.end(data.subarray(start, end + 1));
  } else {
    res.writeHead(200, {'Content-Type': type, 'Accept-Ranges': 'bytes', 'Content-Length': data.length});
    res.end(data);
  }
});
await new Promise(r => server.listen(0, '127.0.0.1', r));
const base = `http://127.0.0.1:${server.address().port}/`;
const browser = await chromium.launch({executablePath: '/usr/bin/chromium', headless: true,
  args: ['--no-sandbox', '--disable-gpu', '--no-first-run', '--disable-background-networking',
         '--disable-component-update', '--autoplay-policy=no-user-gesture-required']});
let failed = 0;
try {
  const page = await browser.newPage();
  await page.goto(base + 'page');
  console.log(`chromium ${browser.version()}`);
  for (const f of files) {
    const r = await page.evaluate(async (src) => {
      const v = document.createElement('video');
      v.muted = true; v.preload = 'auto'; v.src = src;
      document.body.appendChild(v);
      const t0 = Date.now();
      while (Date.now() - t0 < 10000 && v.readyState < 2 && !v.error) await new Promise(r => setTimeout(r, 50));
      let played = false;
      if (v.readyState >= 2) { try { await v.play(); await new Promise(r => setTimeout(r, 300)); played = v.currentTime > 0; } catch (e) {} }
      const out = {readyState: v.readyState, duration: v.duration, error: v.error ? v.error.code + ' ' + v.error.message : null,
                   width: v.videoWidth, played,
                   canPlay: v.canPlayType(src.endsWith('.webm') ? 'video/webm' : 'video/mp4')};
      v.remove();
      return out;
    }, base + encodeURIComponent(path.basename(f)));
    const ok = r.readyState >= 2 && Number.isFinite(r.duration) && r.duration > 0;
    if (!ok) failed++;
    console.log(`${ok ? 'PLAYS' : 'FAILS'} ${path.basename(f)} ${JSON.stringify(r)}`);
  }
} finally {
  await browser.close();
  server.close();
}
process.exit(failed);
