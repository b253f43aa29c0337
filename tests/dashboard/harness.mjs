// What the dashboard's browser tests share (ui_test.mjs, history_test.mjs, map_test.mjs): the
// one skip/fail policy of the C++ tests for absent inputs (tests/common/test_paths.h), the
// checks and their tally, free ports, playwright-core's Chromium.
import fs from 'node:fs';
import net from 'node:net';
import {createRequire} from 'node:module';

// Each [what, path]: a path that is set but absent skips the test (exit 77), or fails it under
// P2CWS_REQUIRE_DATA=1.
export function requireInputs(inputs) {
  for (const [what, p] of inputs) {
    if (p && !fs.existsSync(p)) {
      const why = `${what} missing: ${p} (scripts/setup.sh)`;
      if (process.env.P2CWS_REQUIRE_DATA === '1') { console.error('FAIL ' + why); process.exit(1); }
      console.log('SKIP ' + why); process.exit(77);
    }
  }
}

const tally = {passes: 0, failures: 0};
export function check(cond, what) {
  if (cond) { tally.passes++; console.log('ok   ' + what); } else { tally.failures++; console.log('FAIL ' + what); }
}
export const failures = () => tally.failures;
// Prints the tally and exits 1 on any failure.
export function finish(extra = '') {
  console.log(`${tally.passes} passed, ${tally.failures} failed${extra}`);
  process.exit(tally.failures ? 1 : 0);
}

export const freePort = () => new Promise(res => {
  const s = net.createServer();
  s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => res(p)); });
});
export const sleep = ms => new Promise(r => setTimeout(r, ms));

// Debian's Chromium, headless, nothing fetched from outside; `extra` adds flags.
export function launchChromium(extra = []) {
  const require = createRequire(import.meta.url);
  const {chromium} = require('playwright-core');
  return chromium.launch({executablePath: '/usr/bin/chromium', headless: true,
    args: ['--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
           '--disable-background-networking', '--disable-component-update', '--disable-sync',
           ...extra]});
}
