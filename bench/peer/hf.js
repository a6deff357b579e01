// SPDX-License-Identifier: Apache-2.0
// acttok: the Hugging Face side of the peer comparison (npm tokenizers@0.23.2 under Node.js 20), run by compare.py.
//
//   node hf.js train <words.txt> <tokenizer.json>           prints {"train_s", "train_cpu_s"}
//   node hf.js encode <tokenizer.json> <words.txt> <reps> <pieces.i32>   prints {"best_s", "median_s"} (CPU s)
//
// words.txt: one sequence per line, one character per symbol. Training is the binding's only trainer: the model's
// default BpeTrainer (vocab_size 30000, min_frequency 0) with a whitespace-split pre-tokenizer, so each line is one
// word. Encoding uses encodeBatch; run it with TOKENIZERS_PARALLELISM=false and RAYON_NUM_THREADS=1 for one thread.
// pieces.i32: per sequence its token count, then each token's length in symbols (characters).
'use strict';
const fs = require('fs');
const tk = require('tokenizers');

const [cmd, ...args] = process.argv.slice(2);
const now = () => Number(process.hrtime.bigint()) / 1e9;
// CPU seconds of the process (all threads), the measure that stays meaningful on a shared machine.
const cpu = () => { const u = process.cpuUsage(); return (u.user + u.system) / 1e6; };

async function main() {
  if (cmd === 'train') {
    const [words, out] = args;
    const t = new tk.Tokenizer(tk.BPE.empty());
    t.setPreTokenizer(tk.whitespaceSplitPreTokenizer());
    const t0 = now(), c0 = cpu();
    t.train([words]);
    const train_s = now() - t0, train_cpu_s = cpu() - c0;
    t.save(out, false);
    console.log(JSON.stringify({ train_s, train_cpu_s, vocab: t.getVocabSize() }));
  } else if (cmd === 'encode') {
    const [model, words, reps, out] = args;
    const t = tk.Tokenizer.fromFile(model);
    const lines = fs.readFileSync(words, 'utf8').split('\n').filter((l) => l.length > 0);
    const times = [];
    let encodings = null;
    for (let r = 0; r < Number(reps); ++r) {
      const c0 = cpu();
      encodings = await t.encodeBatch(lines, { addSpecialTokens: false });
      times.push(cpu() - c0);
    }
    // Token lengths from the vocabulary (outside the timed loop).
    const length = new Map();
    for (const [token, id] of Object.entries(t.getVocab())) length.set(id, [...token].length);
    const pieces = [];
    for (const e of encodings) {
      const ids = e.getIds();
      pieces.push(ids.length);
      for (const id of ids) pieces.push(length.get(id));
    }
    fs.writeFileSync(out, Buffer.from(new Int32Array(pieces).buffer));
    times.sort((a, b) => a - b);
    console.log(JSON.stringify({ best_s: times[0], median_s: times[Math.floor(times.length / 2)] }));
  } else {
    console.error('usage: node hf.js train|encode ...');
    process.exit(2);
  }
}
main().catch((e) => {
  console.error(e);
  process.exit(1);
});
