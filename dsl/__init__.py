"""ipu.dsl: task files read with positions, validated, ready for the checker.

>>> from ipu.dsl import load_task_text
>>> spec = load_task_text("ipu: 1\\ntask: demo\\n", "demo.yaml")
>>> spec.task, spec.span.line
('demo', 1)

The expression parser (``ipu.dsl.parser``) is not imported here; the semantic checker
imports it when it parses the formulas the schema keeps as located text.
"""

from .errors import DslError, ExpressionSyntaxError, SchemaError, TaskError, TaskErrors, YamlError
from .schema import (
    PrefsSpec,
    TaskSpec,
    load_prefs_file,
    load_prefs_text,
    load_task_file,
    load_task_text,
    task_json_schema,
)
from .source import Origin, Span
from .yamlpos import load_yaml

__all__ = [
    "load_task_file",
    "load_task_text",
    "load_prefs_file",
    "load_prefs_text",
    "load_yaml",
    "TaskSpec",
    "PrefsSpec",
    "task_json_schema",
    "Span",
    "Origin",
    "TaskError",
    "DslError",
    "YamlError",
    "SchemaError",
    "ExpressionSyntaxError",
    "TaskErrors",
]
