"""Front-end pieces shared by the program languages of gpuemu.

* :mod:`gpuemu.lang.text`: what a line is (``\\r\\n``, ``\\r``, ``\\n``), and the line index
  that turns offsets into (line, column) positions;
* :mod:`gpuemu.lang.lexer`: the lexer driven by a per-language token table, and the shared
  :class:`~gpuemu.lang.lexer.Token`;
* :mod:`gpuemu.lang.cursor`: the parsing cursor the recursive-descent parsers stand on;
* :mod:`gpuemu.lang.comments`: comments carried over to formatted texts;
* :mod:`gpuemu.lang.terms`: the terms (``Src``, ``Const``, ``Call``) in which every language's
  ``semantics`` table defines its operations once, evaluated on arrays by the interpreters and
  printed by the code generators.

The diagnostics themselves (:class:`~gpuemu.diagnostics.DiagnosticSink`, its cap on the number
of errors, :class:`~gpuemu.ProgramError`) are in :mod:`gpuemu.diagnostics`. Each language keeps
its own token table, grammar and messages.
"""
