// Loads a TF.js graph model from disk without the network (shared by run_tfjs.js and
// tools/bench/tfjs_wasm_runner.js).
'use strict';

const fs = require('fs');
const path = require('path');

// An IOHandler that reads a graph model from disk: model.json plus the shards in the order the
// weights manifest lists them (what tf.io.http would fetch, without the network).
function fileHandler(jsonPath) {
  return {
    load: async () => {
      const model = JSON.parse(fs.readFileSync(jsonPath, 'utf8'));
      const dir = path.dirname(jsonPath);
      const weightSpecs = [];
      const buffers = [];
      for (const group of model.weightsManifest) {
        for (const p of group.paths) {
          const file = path.join(dir, p);
          if (!fs.existsSync(file)) throw new Error(`${jsonPath}: weight shard '${p}' is missing`);
          buffers.push(fs.readFileSync(file));
        }
        weightSpecs.push(...group.weights);
      }
      const all = Buffer.concat(buffers);
      const weightData = all.buffer.slice(all.byteOffset, all.byteOffset + all.byteLength);
      return {
        modelTopology: model.modelTopology,
        format: model.format,
        generatedBy: model.generatedBy,
        convertedBy: model.convertedBy,
        signature: model.signature,
        userDefinedMetadata: model.userDefinedMetadata,
        weightSpecs,
        weightData,
      };
    },
  };
}

module.exports = { fileHandler };
