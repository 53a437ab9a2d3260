// Tokenizes .dex files with the VS Code extension's TextMate grammar, as VS Code does
// (vscode-textmate with the Oniguruma regex engine, both from editors/vscode/node_modules).
// Usage: node tokenize.js EXTENSION_DIR FILE...; prints JSON: {file: [[start, end, [scopes]]
// per token] per line}, offsets in UTF-16 code units as in JavaScript strings.
"use strict";

const fs = require("fs");
const path = require("path");
const { createRequire } = require("module");

async function main() {
  const [extensionDir, ...files] = process.argv.slice(2);
  const load = createRequire(path.join(path.resolve(extensionDir), "package.json"));
  const textmate = load("vscode-textmate");
  const oniguruma = load("vscode-oniguruma");
  const wasm = fs.readFileSync(path.join(path.dirname(load.resolve("vscode-oniguruma")), "onig.wasm"));
  await oniguruma.loadWASM(wasm.buffer.slice(wasm.byteOffset, wasm.byteOffset + wasm.byteLength));
  const manifest = JSON.parse(fs.readFileSync(path.join(extensionDir, "package.json"), "utf8"));
  const contributed = manifest.contributes.grammars[0];
  const registry = new textmate.Registry({
    onigLib: Promise.resolve({
      createOnigScanner: (patterns) => new oniguruma.OnigScanner(patterns),
      createOnigString: (text) => new oniguruma.OnigString(text),
    }),
    loadGrammar: async (scopeName) => {
      if (scopeName !== contributed.scopeName) return null;
      const grammarPath = path.join(extensionDir, contributed.path);
      return textmate.parseRawGrammar(fs.readFileSync(grammarPath, "utf8"), grammarPath);
    },
  });
  const grammar = await registry.loadGrammar(contributed.scopeName);
  const out = {};
  for (const file of files) {
    let stack = textmate.INITIAL;
    out[file] = fs.readFileSync(file, "utf8").split("\n").map((line) => {
      const result = grammar.tokenizeLine(line, stack);
      stack = result.ruleStack;
      return result.tokens.map((t) => [t.startIndex, Math.min(t.endIndex, line.length), t.scopes]);
    });
  }
  process.stdout.write(JSON.stringify(out));
}

main().catch((error) => {
  console.error(error);
  process.exit(1);
});
