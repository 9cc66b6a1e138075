"""ipu — interactive planning under uncertainty.

The top-level folders of the repository form one namespace: ``dsl/`` is
``ipu.dsl``, ``compiler/`` is ``ipu.compiler``, ``runtime/`` is ``ipu.runtime``,
``hardware/`` is ``ipu.hardware`` and ``cli/`` is ``ipu.cli``.
"""

__version__ = "0.1.0"
