"""The compiled form: the typed IR (:mod:`dexlang.compiled.ir`), the contract between the
compiler (:mod:`dexlang.compiler`) and the stages after it.  It imports nothing of the pipeline.
"""
