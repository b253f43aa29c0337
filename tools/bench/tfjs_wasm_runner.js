// TF.js with @tensorflow/tfjs-backend-wasm (SIMD) running the ORIGINAL TF.js graph models of the npm model package, behind
// the request protocol of bench/bench_nn.cpp, for tools/bench_peers.py:
//   node tools/bench/tfjs_wasm_runner.js SPEC.json THREADS
//   stdin lines "run MODEL_ID THREADS MIN_MS MIN_ITERS" (THREADS must equal the process's)
// The WASM backend takes its thread count once, before it starts. In Node it always runs one
// thread: tfjs 4.22 turns the threaded build off under Node (WASM_HAS_MULTITHREAD_SUPPORT is
// false there), and forcing it on fails (its pthread workers come from blob: URLs, which
// worker_threads rejects with ERR_WORKER_PATH); "ready" reports the count actually used. Each run executes only the model's requested outputs (spec "tfjs_outputs":
// the nodes our ONNX files keep, so TF.js prunes the same heads) and reads them back
// (dataSync), as the other runners have their outputs in memory. Answers "ok T1 T2 ..." (each T
// as WALL:CPU ms, CPU = the whole process, process.cpuUsage) or
// "error MESSAGE"; the first line printed is "ready THREADS_USED SIMD".
'use strict';

const fs = require('fs');
const path = require('path');
const readline = require('readline');
const { fileHandler } = require('../reference/tfjs_file_handler');

const spec = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
const threads = Number(process.argv[3] || 1);
const models = new Map();
let tf;

async function init() {
  tf = require('@tensorflow/tfjs');
  const wasm = require('@tensorflow/tfjs-backend-wasm');
  const dist = path.dirname(require.resolve('@tensorflow/tfjs-backend-wasm/dist/tfjs-backend-wasm.wasm'));
  wasm.setWasmPaths(dist + path.sep);
  wasm.setThreadsCount(threads);
  await tf.setBackend('wasm');
  await tf.ready();
  const used = typeof wasm.getThreadsCount === 'function' ? wasm.getThreadsCount() : 1;
  const simd = await tf.env().getAsync('WASM_HAS_SIMD_SUPPORT');
  process.stdout.write(`ready ${used} ${simd ? 1 : 0}\n`);
}

async function model(id) {
  if (!models.has(id)) {
    const m = spec.models[id];
    if (!m || !m.tfjs_json) throw new Error(`no TF.js graph for '${id}'`);
    const g = await tf.loadGraphModel(fileHandler(m.tfjs_json));
    const buf = fs.readFileSync(m.input);
    const data = new Float32Array(buf.buffer.slice(buf.byteOffset, buf.byteOffset + buf.byteLength));
    const x = tf.tensor4d(data, m.input_nhwc, 'float32');
    models.set(id, { g, x, outputs: m.tfjs_outputs });
  }
  return models.get(id);
}

function runOnce(m) {
  const outs = m.g.execute(m.x, m.outputs);
  const list = Array.isArray(outs) ? outs : [outs];
  for (const t of list) t.dataSync();
  tf.dispose(list);
}

async function handle(line) {
  const [cmd, id, th, minMs, minIters] = line.trim().split(/\s+/);
  if (cmd === 'quit') process.exit(0);
  if (cmd !== 'run') throw new Error(`bad request '${line}'`);
  if (Number(th) !== threads) throw new Error(`this process runs ${threads} threads, not ${th}`);
  const m = await model(id);
  runOnce(m);  // warm-up
  const ms = [];
  const start = process.hrtime.bigint();
  while (ms.length < Number(minIters) || Number(process.hrtime.bigint() - start) / 1e6 < Number(minMs)) {
    const t0 = process.hrtime.bigint();
    const c0 = process.cpuUsage();
    runOnce(m);
    const c = process.cpuUsage(c0);
    const wall = Number(process.hrtime.bigint() - t0) / 1e6;
    ms.push(`${wall.toFixed(4)}:${((c.user + c.system) / 1e3).toFixed(4)}`);
  }
  return 'ok ' + ms.join(' ');
}

let chain = init().catch((e) => {
  process.stdout.write('error ' + String(e.message || e) + '\n');
  process.exit(1);
});
const rl = readline.createInterface({ input: process.stdin });
rl.on('line', (line) => {
  chain = chain.then(() => handle(line)).then(
    (out) => process.stdout.write(out + '\n'),
    (e) => process.stdout.write('error ' + String(e.message || e).replace(/\n/g, ' ') + '\n'));
});
rl.on('close', () => chain.then(() => process.exit(0)));
