"""docs/api.md's examples, run in order in one namespace, from a folder holding the
project's tasks (so that the files they write land in a temporary folder)."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

def examples() -> list[str]:
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    return re.findall(r"```python\n(.*?)```", text, re.S)


def test_the_api_page_has_examples():
    assert len(examples()) >= 4


def test_the_api_page_examples_run(tmp_path, monkeypatch, shared_cache):
    monkeypatch.setenv("IPU_CACHE_DIR", str(shared_cache))
    (tmp_path / "tasks").symlink_to(ROOT / "tasks")
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    for i, block in enumerate(examples()):
        code = compile(block, f"docs/api.md example {i + 1}", "exec")
        exec(code, namespace)           # the page's own examples, not user input
    assert (tmp_path / "p.json").is_file()
