"""The dexlang language server (``dex lsp``): the checker, hover, completion, definitions,
references and the outline in any editor that speaks LSP over stdio.

* :mod:`~dexlang.lsp.cli` - the ``dex lsp`` subcommand (imports nothing heavy);
* :mod:`~dexlang.lsp.server` - the pygls server: documents, debounced checks, the features;
* :mod:`~dexlang.lsp.documents` - a document checked as ``dex check`` checks its file;
* :mod:`~dexlang.lsp.diagnostics` - errors as diagnostics;
* :mod:`~dexlang.lsp.index` - definitions and uses of names across ``use`` imports;
* :mod:`~dexlang.lsp.hover`, :mod:`~dexlang.lsp.symbols` - hover text and the outline;
* :mod:`~dexlang.lsp.positions` - dexlang's code-point columns and LSP's code units.

Completion is :mod:`dexlang.completion`, shared with the REPL.
"""

__all__: list[str] = []
