// Runs the ORIGINAL TF.js graph models on the fixture inputs and writes the reference outputs
// that the converted ONNX models are checked against (tests/fixtures/models/README.md).
//
//   node tools/reference/run_tfjs.js --models-dir DIR --plan PLAN.json --fixtures DIR
//
// PLAN.json is produced by `tools/manifest.py fixture-plan` from models/manifest and the fixture
// list; it names, per model, the json file, input size and scale, the TF outputs to fetch and
// what to store of each. Uses the pure-JS CPU backend of @tensorflow/tfjs (no tfjs-node, no
// network): the model is loaded through a file IO handler that reads model.json and its shards.
'use strict';

const fs = require('fs');
const path = require('path');
const { decodePng } = require('./png');
const { xorshift32Bytes } = require('./prng');
const { writeF32 } = require('./f32');
const { fileHandler } = require('./tfjs_file_handler');

function parseArgs(argv) {
  const args = {};
  for (let i = 2; i < argv.length; i += 2) {
    const key = argv[i];
    if (!key.startsWith('--') || i + 1 >= argv.length) {
      throw new Error(`bad argument '${key}'`);
    }
    args[key.slice(2)] = argv[i + 1];
  }
  for (const need of ['models-dir', 'plan', 'fixtures']) {
    if (!args[need]) throw new Error(`missing --${need}`);
  }
  return args;
}

// HWC RGB uint8 pixels -> [1, H, W, 3] float32 tensor with value = byte * scale.
function inputTensor(tf, pixels, h, w, scale) {
  const f = new Float32Array(h * w * 3);
  for (let i = 0; i < f.length; ++i) f[i] = pixels[i] * scale;
  return tf.tensor4d(f, [1, h, w, 3], 'float32');
}

function selectStored(store, data, shape) {
  // store: {kind: 'full'} | {kind: 'channel', channel: c} | {kind: 'stride', stride: s}
  if (store.kind === 'full') return { data, shape };
  if (store.kind === 'channel') {
    const c = shape[shape.length - 1];
    const n = data.length / c;
    const out = new Float32Array(n);
    for (let i = 0; i < n; ++i) out[i] = data[i * c + store.channel];
    return { data: out, shape: shape.slice(0, -1) };
  }
  if (store.kind === 'stride') {
    const n = Math.ceil(data.length / store.stride);
    const out = new Float32Array(n);
    for (let i = 0; i < n; ++i) out[i] = data[i * store.stride];
    return { data: out, shape: [n] };
  }
  throw new Error(`unknown store kind '${store.kind}'`);
}

async function main() {
  const args = parseArgs(process.argv);
  const tf = require('@tensorflow/tfjs');
  await tf.setBackend('cpu');
  await tf.ready();
  const plan = JSON.parse(fs.readFileSync(args.plan, 'utf8'));
  fs.mkdirSync(args.fixtures, { recursive: true });

  for (const m of plan.models) {
    const jsonPath = path.join(args['models-dir'], m.json);
    const model = await tf.loadGraphModel(fileHandler(jsonPath));
    for (const inp of plan.inputs) {
      let pixels;
      if (inp.kind === 'xorshift32') {
        pixels = xorshift32Bytes(inp.seed, m.height * m.width * 3);
      } else {
        const png = decodePng(fs.readFileSync(path.join(args.fixtures, inp.png[m.name])));
        if (png.width !== m.width || png.height !== m.height) {
          throw new Error(`${inp.png[m.name]} is ${png.width}x${png.height}, ${m.name} needs ` +
                          `${m.width}x${m.height}`);
        }
        pixels = png.rgb;
      }
      const x = inputTensor(tf, pixels, m.height, m.width, m.scale);
      const t0 = Date.now();
      const outs = model.execute(x, m.outputs.map((o) => o.tf_node));
      const list = Array.isArray(outs) ? outs : [outs];
      const ms = Date.now() - t0;
      for (let k = 0; k < m.outputs.length; ++k) {
        const o = m.outputs[k];
        const data = list[k].dataSync();
        const shape = list[k].shape;
        for (const st of o.store) {
          const sel = selectStored(st, data, shape);
          const file = `${m.name}.${inp.name}.${st.file_suffix}.f32`;
          writeF32(path.join(args.fixtures, file), sel.shape, sel.data);
          console.log(`${file}: [${sel.shape.join(', ')}]`);
        }
      }
      console.log(`${m.name} on ${inp.name}: ${ms} ms`);
      tf.dispose(list);
      x.dispose();
    }
    model.dispose();
  }
}

main().catch((e) => {
  console.error(`run_tfjs: error: ${e.message}`);
  process.exit(1);
});
