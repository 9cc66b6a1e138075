"""The app end to end in real headless Chromium (Debian's package, driven by Playwright):
a person builds the "no yellow box on level 1" preference from the drop-downs, sees a
malformed one refused beside its field, saves it, plans with it, and runs a trial in
which the robot's questions are answered in the dialog, as a person who looks at the
boxes would; then the saved file and the trial's outcome are checked on disk.

Set IPU_UI_SCREENSHOTS=DIR to keep the pages' screenshots (docs/ui.md shows them).
"""

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

sync_api = pytest.importorskip("playwright.sync_api")
pytest.importorskip("starlette")

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
if CHROMIUM is None:
    pytest.skip("Debian's chromium is not installed (make installs it with apt-get when run "
                "as root)", allow_module_level=True)

from ipu.cli.main import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
TASK = ROOT / "tasks" / "box_stacking.yaml"
SCENE = ["boxes=4", "yellow_boxes=2", "questions=5", "height_limit=1"]
# Flags for a closed network: no background connections the machine would refuse.
QUIET = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
         "--disable-background-networking", "--disable-component-update", "--disable-sync"]
FOUNDATION_TOP = 0.05      # metres: the foundation is one unit (5 cm) tall


@pytest.fixture
def server(tmp_path, shared_cache):
    out = tmp_path / "out"
    env = {**os.environ, "IPU_CACHE_DIR": str(shared_cache), "PYTHONUNBUFFERED": "1"}
    params = [a for p in SCENE for a in ("-p", p)]
    proc = subprocess.Popen([sys.executable, "-m", "ipu.cli.main", "serve", str(TASK), *params,
                             "--port", "0", "--out", str(out)], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, env=env)
    line = proc.stdout.readline()
    match = re.search(r"http://127\.0\.0\.1:\d+/", line)
    if match is None:
        proc.kill()
        raise AssertionError(f"ipu serve did not start: {line}{proc.stdout.read()}")
    yield match.group(0), out
    proc.terminate()
    proc.wait(timeout=30)


@pytest.fixture
def page():
    with sync_api.sync_playwright() as p:
        browser = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=QUIET)
        page = browser.new_page(viewport={"width": 1200, "height": 900})
        yield page
        browser.close()


@pytest.fixture
def shots(tmp_path):
    folder = Path(os.environ.get("IPU_UI_SCREENSHOTS") or tmp_path / "shots")
    folder.mkdir(parents=True, exist_ok=True)

    def take(page, name, locator=None):
        path = folder / f"{name}.png"
        (locator or page).screenshot(path=str(path))
        assert path.stat().st_size > 5_000          # a page, not a blank
    return take


def truthful_choice(page, url, question) -> int:
    """The answer a person looking at the box gives: the numbered place nearest to the
    coin (the world's drawing has it)."""
    trial = page.evaluate(f"fetch('{url}api/trials/' + trialId).then(r => r.json())")
    name = re.search(r"\((\w+)\)", question["action"]).group(1)
    body = next(b for b in trial["scenes"][-1]["bodies"] if b["name"] == name)
    xs = [c[0] for c in body["corners"]]
    share = (body["point"][0] - min(xs)) / (max(xs) - min(xs))
    return min(question["choices"], key=lambda c: abs(c["place"] - share))["number"]


def test_preferences_plan_and_a_trial_with_questions(server, page, shots, capsys):
    url, out = server
    page.goto(url)
    page.get_by_role("button", name="Add a preference").click()
    row = page.locator(".row").first
    row.locator("select[name=quantifier]").select_option("all")
    row.locator("select[name=select_prop]").select_option("color")
    row.locator("select[name=select_value]").select_option("yellow")
    row.locator("select[name=prop]").select_option("level")
    row.locator("select[name=relation]").select_option("!=")
    row.locator("select[name=value]").select_option("1")

    # A malformed preference: "at step" without a step is refused beside that field.
    row.locator("select[name=scope]").select_option("step")
    page.locator(".row input[name=step]").fill("")
    sync_api.expect(page.locator(".row .field-error")).to_contain_text("choose a time step")
    sync_api.expect(page.locator(".row input[name=step]")).to_have_class(re.compile("invalid"))
    page.locator(".row select[name=scope]").select_option("always")
    sync_api.expect(page.locator(".row .field-error")).to_be_hidden()
    sync_api.expect(page.locator("#words li")).to_have_text(
        "Every box with color yellow: its level is not 1, at every step.")

    # A bad request: a file name that would leave the output folder.
    page.locator("#filename").fill("../outside.yaml")
    page.get_by_role("button", name="Save preferences").click()
    sync_api.expect(page.locator("#message")).to_contain_text("not a file name ipu writes")
    assert not (out.parent / "outside.yaml").exists()

    page.locator("#filename").fill("no_yellow_on_level_1.yaml")
    page.get_by_role("button", name="Save preferences").click()
    sync_api.expect(page.locator("#saved")).to_contain_text("Saved as no_yellow_on_level_1.yaml")
    page.locator("details summary").click()
    shots(page, "preferences")

    saved = out / "no_yellow_on_level_1.yaml"
    text = saved.read_text()
    assert "where: {color: yellow}\n    require: level != 1\n    scope: always" in text
    assert main(["check", str(TASK), "--prefs", str(saved)]) == 0
    capsys.readouterr()

    page.get_by_role("link", name="Plan and run").click()
    sync_api.expect(page.locator("#prefs")).to_have_value("no_yellow_on_level_1.yaml")
    for field, value in (("length", "10"), ("width", "8"), ("particles", "300"),
                         ("iterations", "10")):
        page.locator(f"#{field}").fill(value)
    page.get_by_role("button", name="Plan").click()
    sync_api.expect(page.locator("#plan-result")).to_contain_text(
        "cexact policy", timeout=600_000)
    sync_api.expect(page.locator("#plan-result")).to_contain_text(
        "Preferences kept in 100.0% of trials")
    shots(page, "plan")

    page.locator("#trial-seed").fill("1")
    page.get_by_role("button", name="Run a trial").click()
    dialog = page.locator("#question")
    sync_api.expect(dialog).to_be_visible(timeout=60_000)
    shots(page, "question")
    answered = 0
    while True:
        page.wait_for_function("document.getElementById('question').open || "
                               "document.getElementById('outcome').textContent !== ''",
                               timeout=60_000)
        if not dialog.evaluate("d => d.open"):
            break
        question = page.evaluate("fetch('/api/trials/' + trialId).then(r => r.json())")["question"]
        assert len(dialog.locator("#asked-box input[type=radio]").all()) == 2
        number = truthful_choice(page, url, question)
        dialog.get_by_label(re.compile(f"^answer {number}:")).check()
        dialog.get_by_role("button", name="OK").click()
        answered += 1
        page.wait_for_function(f"!document.getElementById('question').open || "
                               f"askedId !== {question['id']}")
    sync_api.expect(page.locator("#outcome")).to_contain_text("Success", timeout=60_000)
    sync_api.expect(page.locator(".bar[data-name='unknown_1.coin']").first).to_be_visible()
    shots(page, "trial")

    assert answered >= 1
    summary = json.loads((out / "trial-2.json").read_text())
    assert summary["success"] and summary["questions"] == answered
    assert page.locator("#steps tbody tr").count() == summary["actions"]
    trial = page.evaluate("fetch('/api/trials/' + trialId).then(r => r.json())")
    for scene in trial["scenes"]:                       # the preference, kept at every step
        for body in scene["bodies"]:
            if body["labels"]["color"] == "yellow":
                bottom = min(c[1] for c in body["corners"])
                assert abs(bottom - FOUNDATION_TOP) > 0.01, (body["name"], scene)
