// ONNX Runtime (npm onnxruntime-node, CPU execution provider) behind the request protocol of
// bench/bench_nn.cpp, for tools/bench_peers.py:
//   node tools/bench/ort_runner.js SPEC.json      then stdin lines "run MODEL_ID THREADS MIN_MS MIN_ITERS"
// Each model runs the ORT variant of our converted ONNX file (spec "ort_onnx": Clip with min/max
// inputs, as ORT requires) with one session per thread count: intra-op threads = THREADS,
// inter-op 1, sequential execution, all graph optimisations. Answers "ok T1 T2 ..." (ms per
// inference, after one warm-up run) or "error MESSAGE", each T as WALL:CPU (ms; CPU = time of the
// whole process, all threads, process.cpuUsage).
'use strict';

const fs = require('fs');
const readline = require('readline');
const ort = require('onnxruntime-node');

const spec = JSON.parse(fs.readFileSync(process.argv[2], 'utf8'));
const sessions = new Map();

function readInput(path, dims) {
  const buf = fs.readFileSync(path);
  const nhwc = new Float32Array(buf.buffer, buf.byteOffset, buf.byteLength / 4);
  const [n, h, w, c] = dims;
  if (nhwc.length !== n * h * w * c) throw new Error(`${path}: ${nhwc.length} floats, expected ${n * h * w * c}`);
  const nchw = new Float32Array(nhwc.length);
  for (let y = 0; y < h; ++y)
    for (let x = 0; x < w; ++x)
      for (let k = 0; k < c; ++k) nchw[(k * h + y) * w + x] = nhwc[(y * w + x) * c + k];
  return new ort.Tensor('float32', nchw, [n, c, h, w]);
}

async function session(id, threads) {
  const key = `${id}/${threads}`;
  if (!sessions.has(key)) {
    const m = spec.models[id];
    if (!m) throw new Error(`unknown model '${id}'`);
    const s = await ort.InferenceSession.create(m.ort_onnx, {
      executionProviders: ['cpu'],
      intraOpNumThreads: threads,
      interOpNumThreads: 1,
      executionMode: 'sequential',
      graphOptimizationLevel: 'all',
    });
    const feeds = { [s.inputNames[0]]: readInput(m.input, m.input_nhwc) };
    sessions.set(key, { s, feeds });
  }
  return sessions.get(key);
}

async function handle(line) {
  const [cmd, id, threads, minMs, minIters] = line.trim().split(/\s+/);
  if (cmd === 'quit') process.exit(0);
  if (cmd !== 'run') throw new Error(`bad request '${line}'`);
  const { s, feeds } = await session(id, Number(threads));
  await s.run(feeds);  // warm-up
  const ms = [];
  const start = process.hrtime.bigint();
  while (ms.length < Number(minIters) || Number(process.hrtime.bigint() - start) / 1e6 < Number(minMs)) {
    const t0 = process.hrtime.bigint();
    const c0 = process.cpuUsage();
    await s.run(feeds);
    const c = process.cpuUsage(c0);
    const wall = Number(process.hrtime.bigint() - t0) / 1e6;
    ms.push(`${wall.toFixed(4)}:${((c.user + c.system) / 1e3).toFixed(4)}`);
  }
  return 'ok ' + ms.join(' ');
}

const rl = readline.createInterface({ input: process.stdin });
let chain = Promise.resolve();
rl.on('line', (line) => {
  chain = chain.then(() => handle(line)).then(
    (out) => process.stdout.write(out + '\n'),
    (e) => process.stdout.write('error ' + String(e.message || e).replace(/\n/g, ' ') + '\n'));
});
rl.on('close', () => chain.then(() => process.exit(0)));
