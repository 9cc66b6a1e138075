"""ipu.compiler: semantic checks (task spec -> typed IR) and compilation to kernels.

>>> from ipu.dsl import load_task_file
>>> from ipu.compiler import check_task, compile_task
>>> task = check_task(load_task_file("tasks/tiger.yaml"))     # doctest: +SKIP
>>> model = compile_task(task)                                 # doctest: +SKIP
"""

from .check import CheckOptions, check_task
from .files import compile_file
from .model import Model, ModelFault, compile_task

__all__ = ["check_task", "CheckOptions", "compile_file", "compile_task", "Model",
           "ModelFault"]
