"""Policy files back to what made them: the task's Model rebuilt from the recorded task
and parameters (refused when the task has changed since), the graph, and the settings
replanning uses."""

from __future__ import annotations

from ipu.runtime.pgi import PGISettings

from .tasks import compile_checked, load_checked


def load_policy_model(path, task_override=None, prefs_override=None):
    """(document, graph, model) of a policy file; the task and preference files are
    found where the policy says, unless given again (moved). PolicyFileError for a file
    that is damaged or was planned for another version of the task."""
    from ipu.runtime.knowledge import apply_knowledge, knowledge_from_json
    from ipu.runtime.policy_file import (check_against_model, check_task_hash,
                                         graph_from_document, read_policy)
    doc = read_policy(path)
    settings = doc["solver"]["settings"]
    task_path = task_override or doc["task"]["path"]
    prefs = prefs_override or settings.get("prefs")
    params = [f"{k}={v}" for k, v in doc["task"]["params"].items()]
    _, task = load_checked(task_path, params, prefs,
                           origin=f"<the parameters recorded in {path}>")
    model = compile_checked(task, task_path, prefs)
    check_task_hash(doc, model, path)
    check_against_model(doc, model, path)
    if "knowledge" in doc:
        model = apply_knowledge(model, knowledge_from_json(model, doc["knowledge"]["marginals"]))
    return doc, graph_from_document(doc), model


def replan_settings(doc, settings_type=PGISettings):
    """The policy's own solver settings, for plans made during execution; SettingsError
    when the file's settings are unusable."""
    known = settings_type.__dataclass_fields__
    kept = {k: v for k, v in doc["solver"]["settings"].items() if k in known}
    settings = settings_type(**kept)
    settings.validate()
    return settings
