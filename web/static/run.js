// The plan-and-run page: plan with a saved preference file (progress polled while the
// server plans), then run a trial step by step; when the robot asks, a dialog shows
// the body asked about with each possible answer where it would be, and "don't know".
"use strict";

let task = null;
let planId = null;
let trialId = null;
let askedId = null;
const $ = (id) => document.getElementById(id);
const PHASES = {
  checking: "Checking the task and the preferences…",
  compiling: "Compiling the task (the first time on this machine takes a while)…",
  planning: "Planning…",
  writing: "Writing the policy file…",
};

function number(id) { return Number($(id).value); }
// A number for people; the server sends null for a value nobody measured.
function shown(value, digits = 3) { return value === null || value === undefined ? "—" : value.toFixed(digits); }

async function plan() {
  showMessage($("message"), null);
  $("plan").disabled = true;
  $("run").disabled = true;
  const settings = { length: number("length"), width: number("width"), particles: number("particles"),
                     iterations: number("iterations"), seed: number("plan-seed") };
  const { ok, data } = await api("POST", "/api/plans", { prefs: $("prefs").value || null, settings });
  if (!ok) { showMessage($("message"), data.error); $("plan").disabled = false; return; }
  planId = data.id;
  $("plan-status").hidden = false;
  $("plan-progress").max = settings.iterations;
  $("plan-result").textContent = "";
  let job = data;
  while (job.state === "running") {
    showPlan(job);
    await sleep(300);
    const answer = await api("GET", `/api/plans/${planId}`);
    if (!answer.ok) { showMessage($("message"), answer.data.error); break; }
    job = answer.data;
  }
  showPlan(job);
  $("plan").disabled = false;
}

function showPlan(job) {
  const last = job.progress[job.progress.length - 1];
  let phase = PHASES[job.phase] || job.phase;
  if (job.phase === "planning" && last) {
    phase = `Planning: iteration ${last.iteration} of at most ${job.iterations}, value ${shown(last.value)}`;
  }
  $("plan-phase").textContent = `${phase} (${shown(job.elapsed, 1)} s)`;
  $("plan-progress").value = last ? last.iteration : 0;
  if (job.state === "failed") {
    $("plan-phase").textContent = "Planning failed.";
    showMessage($("message"), job.error);
  }
  if (job.state === "done") {
    const r = job.result;
    $("plan-progress").value = $("plan-progress").max;
    $("plan-phase").textContent = `Planned in ${shown(r.plan_s, 1)} s.`;
    let text = `${r.solver} policy: value ${shown(r.value)} after ${r.iterations} iterations` +
               ` (${r.converged ? "converged" : "not converged"}); saved as ${r.policy}.`;
    if (r.constraint_rate !== null) text += ` Preferences kept in ${(100 * r.constraint_rate).toFixed(1)}% of trials.`;
    for (const note of r.notes) text += ` Note: ${note}.`;
    $("plan-result").textContent = text;
    $("run").disabled = false;
  }
}

async function run() {
  showMessage($("message"), null);
  $("run").disabled = true;
  $("outcome").textContent = "";
  $("outcome").className = "outcome";
  const body = { plan: planId, world: $("world").value, seed: number("trial-seed") };
  const { ok, data } = await api("POST", "/api/trials", body);
  if (!ok) { showMessage($("message"), data.error); $("run").disabled = false; return; }
  trialId = data.id;
  askedId = null;
  let job = data;
  while (job.state === "running" || job.state === "asking") {
    showTrial(job);
    await sleep(250);
    const answer = await api("GET", `/api/trials/${trialId}`);
    if (!answer.ok) { showMessage($("message"), answer.data.error); break; }
    if (answer.data.id !== trialId) break;
    job = answer.data;
  }
  showTrial(job);
  $("run").disabled = false;
}

function showTrial(job) {
  const latest = job.scenes[job.scenes.length - 1];
  if (latest) {
    const view = sceneView(job.scenes);
    const asked = job.state === "asking" && job.question ? askedBody(job.question) : null;
    $("tower").replaceChildren(drawScene(latest, view, { highlight: asked }));
    $("film").replaceChildren(...job.scenes.map((scene, i) =>
      el("figure", {}, drawScene(scene, view, { labels: false }),
         el("figcaption", { text: i === 0 ? "start" : `after ${i}` }))));
  } else if (job.scenes.length) {
    $("tower").replaceChildren(el("p", { class: "hint",
      text: "This task has no world: section, so there is no picture of it." }));
  }
  $("steps").tBodies[0].replaceChildren(...job.steps.map((s) =>
    el("tr", { class: s.question ? "question" : null },
       el("td", { text: s.t }), el("td", { text: s.action }),
       el("td", { text: s.observation + (s.replanned ? ` (replanned: ${s.replanned})` : "") }),
       el("td", { text: s.reward }))));
  const last = job.steps[job.steps.length - 1];
  if (last) showBelief(last.belief);
  if (job.state === "asking" && job.question && job.question.id !== askedId) ask(job.question, latest);
  if (job.state === "done") showOutcome(job.summary);
  if (job.state === "failed") showMessage($("message"), job.error);
  if (job.state === "cancelled") $("outcome").textContent = "This trial was stopped for a newer one.";
}

function showBelief(belief) {
  const rows = [];
  for (const [name, dist] of Object.entries(belief || {})) {
    rows.push(el("div", { class: "name", text: name }));
    for (const [value, p] of Object.entries(dist)) {
      const fill = el("div", { class: "fill", style: `width:${(100 * p).toFixed(1)}%` });
      rows.push(el("div", { class: "bar", "data-name": name, "data-value": value },
                   el("span", { text: value }), el("div", { class: "track" }, fill),
                   el("span", { text: `${Math.round(100 * p)}%` })));
    }
  }
  $("belief").replaceChildren(...rows);
}

function showOutcome(summary) {
  const outcome = $("outcome");
  const what = summary.success ? "Success: the task is done" :
    summary.stopped ? `The trial stopped safely: ${summary.stopped}` : `The trial ended: ${summary.status}`;
  outcome.textContent = `${what} in ${summary.actions} actions (${summary.questions} questions asked), ` +
    `discounted reward ${shown(summary.discounted_reward, 2)}.`;
  outcome.className = `outcome ${summary.success ? "success" : "failure"}`;
  outcome.dataset.success = summary.success;
}

// The object a question is about: the argument of ask(name).
function askedBody(question) {
  const match = /\(([^,)]+)\)/.exec(question.action);
  return match ? match[1].trim() : null;
}

function ask(question, scene) {
  askedId = question.id;
  $("question-text").textContent = `The robot asks: ${question.text}`;
  const box = $("asked-box");
  const list = $("choice-list");
  box.replaceChildren();
  list.replaceChildren();
  const placed = question.choices.every((c) => c.place !== null);
  box.hidden = !placed;
  const body = scene && scene.bodies.find((b) => b.name === askedBody(question));
  box.style.background = body ? bodyColour(body) : "";
  for (const choice of question.choices) {
    const radio = el("input", { type: "radio", name: "answer", value: choice.number,
                                "aria-label": `answer ${choice.number}: ${choice.label}` });
    const label = el("label", { title: choice.label }, radio, el("span", { text: ` ${choice.number}` }));
    if (placed) {
      label.style.left = `${(100 * choice.place).toFixed(1)}%`;
      box.append(label);
    } else {
      label.lastChild.textContent = ` ${choice.label}`;
      list.append(label);
    }
  }
  $("question-form").querySelector('input[value="dont-know"]').checked = false;
  $("question").showModal();
}

async function answerQuestion(event) {
  event.preventDefault();
  const chosen = $("question-form").querySelector('input[name="answer"]:checked');
  if (!chosen) return;                  // OK needs a choice; "I don't know" is one
  const answer = chosen.value === "dont-know" ? null : Number(chosen.value);
  const { ok, data } = await api("POST", `/api/trials/${trialId}/answer`, { question: askedId, answer });
  $("question").close();
  if (!ok) showMessage($("message"), data.error);
}

window.addEventListener("DOMContentLoaded", async () => {
  try {
    task = await loadTask();
  } catch (err) {
    showMessage($("message"), err);
    return;
  }
  const wanted = new URLSearchParams(location.search).get("prefs");
  optionList($("prefs"), [["", "no preferences"], ...task.saved.map((n) => [n, n])],
             task.saved.includes(wanted) ? wanted : "");
  if (!task.has_world) {
    $("world").querySelector('option[value="pymunk"]').disabled = true;
  }
  $("plan").addEventListener("click", plan);
  $("run").addEventListener("click", run);
  $("question-form").addEventListener("submit", answerQuestion);
  $("question").addEventListener("cancel", (event) => event.preventDefault());
});
