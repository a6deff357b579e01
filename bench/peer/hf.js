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
//
//   node --expose-gc hf.js encode-ids <tokenizer.json> <lines.json> <reps> <ids.i32>
//       encodeBatch of the JSON array of strings, two ways, each `reps` times after a garbage collection (outside
//       the timed region, so one repetition's garbage is not collected in the next one's time): "warm" (the
//       tokenizer as loaded, word cache on: from the second repetition on, it holds the words it saw, up to its
//       capacity, if the engine caches words that long) and "off" (the same model built with cacheCapacity 0:
//       every word is merged). Prints per way {"first_s", "best_s", "median_s"} (CPU s) and whether the two
//       outputs agree; ids.i32: per string its token count, then the ids.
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
  } else if (cmd === 'encode-ids') {
    const [model, linesPath, reps, out] = args;
    const lines = JSON.parse(fs.readFileSync(linesPath, 'utf8'));
    const saved = JSON.parse(fs.readFileSync(model, 'utf8')).model;
    const merges = saved.merges.map((m) => (typeof m === 'string' ? m.split(' ') : m));
    const uncached = () => {
      const t = tk.Tokenizer.fromFile(model);
      t.setModel(tk.BPE.init(saved.vocab, merges, { cacheCapacity: 0 }));
      return t;
    };
    const run = async (make) => {
      const times = [];
      const t = make();
      let encodings = null;
      for (let r = 0; r < Number(reps); ++r) {
        encodings = null;
        if (global.gc) global.gc();
        const c0 = cpu();
        encodings = await t.encodeBatch(lines, { addSpecialTokens: false });
        times.push(cpu() - c0);
      }
      const first_s = times[0];
      times.sort((a, b) => a - b);
      return { first_s, best_s: times[0], median_s: times[Math.floor(times.length / 2)],
               ids: encodings.map((e) => e.getIds()) };
    };
    const result = { warm: await run(() => tk.Tokenizer.fromFile(model)), off: await run(uncached) };
    const same = (a, b) => a.length === b.length && a.every((x, i) => x.length === b[i].length &&
                                                                x.every((v, k) => v === b[i][k]));
    const agree = same(result.warm.ids, result.off.ids);
    const flat = [];
    for (const ids of result.off.ids) flat.push(ids.length, ...ids);
    fs.writeFileSync(out, Buffer.from(new Int32Array(flat).buffer));
    for (const k of Object.keys(result)) delete result[k].ids;
    console.log(JSON.stringify({ ...result, ways_agree: agree }));
  } else {
    console.error('usage: node hf.js train|encode|encode-ids ...');
    process.exit(2);
  }
}
main().catch((e) => {
  console.error(e);
  process.exit(1);
});
