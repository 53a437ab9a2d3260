// The dexlang extension: starts the dexlang language server (`dex lsp`, stdio) for .dex files.
// The command is the setting dexlang.server.command (default `dex`, found on PATH; point it at
// your project's .venv/bin/dex), its arguments dexlang.server.args (default ["lsp"]).
"use strict";

const vscode = require("vscode");
const { LanguageClient, TransportKind } = require("vscode-languageclient/node");

let client;

function activate(context) {
  const config = vscode.workspace.getConfiguration("dexlang");
  const folder = vscode.workspace.workspaceFolders?.[0]?.uri.fsPath;
  const server = {
    command: config.get("server.command", "dex"),
    args: config.get("server.args", ["lsp"]),
    transport: TransportKind.stdio,
    options: folder ? { cwd: folder } : undefined,
  };
  client = new LanguageClient(
    "dexlang",
    "dexlang language server",
    server,
    {
      documentSelector: [
        { scheme: "file", language: "dexlang" },
        { scheme: "untitled", language: "dexlang" },
      ],
      // imported modules and URDF hands changed on disk: the server checks their importers again
      synchronize: { fileEvents: vscode.workspace.createFileSystemWatcher("**/*.{dex,urdf}") },
    },
  );
  context.subscriptions.push({ dispose: () => client && client.stop() });
  return client.start();
}

function deactivate() {
  return client ? client.stop() : undefined;
}

module.exports = { activate, deactivate };
