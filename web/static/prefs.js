// The preferences page: rows of drop-downs, each a constraint of the thesis' form
// ("all / some objects of a type with a static property's value must have a dynamic
// property in a relation to a value, at every step / at the end / at step t"). Every
// change is sent to the server, which writes the preference file and checks it with
// ipu's own checker; its errors come back placed beside the field they are about.
"use strict";

let task = null;
const rows = [];
let checking = 0;

function blankRow() {
  const type = task.types[0];
  const select = type.select.find((s) => s.prop === "color") || type.select[0];
  const relate = type.relate.find((r) => r.prop === "level") || type.relate[0];
  return {
    quantifier: "all", type: type.name,
    select_prop: select ? select.prop : "", select_value: select ? select.values[0] : "",
    prop: relate.prop, relation: "!=", value: relate.values[Math.min(1, relate.values.length - 1)],
    scope: "always", step: null,
  };
}

function typeOf(row) { return task.types.find((t) => t.name === row.type) || task.types[0]; }

function field(row, index, name, values, onChange) {
  const select = el("select", { name, "aria-label": name.replace("_", " "), "data-row": index });
  optionList(select, values, String(row[name] ?? ""));
  select.addEventListener("change", () => { row[name] = select.value; onChange && onChange(); render(); check(); });
  return select;
}

function rowView(row, index) {
  const type = typeOf(row);
  const selectInfo = type.select.find((s) => s.prop === row.select_prop);
  const relate = type.relate.find((r) => r.prop === row.prop) || type.relate[0];
  const relations = Object.entries(task.relations)
    .filter(([op]) => relate.ordered || op === "==" || op === "!=");
  const parts = [
    field(row, index, "quantifier", [["all", "Every"], ["exists", "Some"]]),
    field(row, index, "type", task.types.map((t) => [t.name, t.name]), () => {
      Object.assign(row, blankRow(), { type: row.type, quantifier: row.quantifier });
      const fresh = typeOf(row);
      row.select_prop = fresh.select[0] ? fresh.select[0].prop : "";
      row.select_value = fresh.select[0] ? fresh.select[0].values[0] : "";
      row.prop = fresh.relate[0].prop; row.value = fresh.relate[0].values[0];
    }),
    el("span", { text: "with" }),
    field(row, index, "select_prop", [["", "(any)"], ...type.select.map((s) => [s.prop, s.prop])], () => {
      const chosen = type.select.find((s) => s.prop === row.select_prop);
      row.select_value = chosen ? chosen.values[0] : "";
    }),
    selectInfo ? field(row, index, "select_value", selectInfo.values.map((v) => [v, v])) : null,
    el("span", { text: ": its" }),
    field(row, index, "prop", type.relate.map((r) => [r.prop, r.prop]), () => {
      const chosen = type.relate.find((r) => r.prop === row.prop);
      row.value = chosen.values[0];
    }),
    field(row, index, "relation", relations.map(([op, words]) => [op, words])),
    field(row, index, "value", relate.values.map((v) => [v, v])),
    field(row, index, "scope", [["always", "at every step"], ["end", "when the task ends"], ["step", "at step"]], () => {
      row.step = row.scope === "step" ? (row.step ?? 1) : null;
    }),
  ];
  if (row.scope === "step") {
    const step = el("input", { type: "number", name: "step", min: 0, max: 100000, value: row.step ?? 1,
                               "aria-label": "step", "data-row": index, style: "width:5rem" });
    step.addEventListener("input", () => { row.step = step.value === "" ? null : Number(step.value); check(); });
    parts.push(step);
  }
  parts.push(el("button", { type: "button", class: "remove", text: "Remove",
                            onclick: () => { rows.splice(index, 1); render(); check(); } }));
  return el("div", { class: "row", "data-row": index }, ...parts, el("div", { class: "field-error", hidden: true }));
}

function render() {
  document.getElementById("rows").replaceChildren(...rows.map(rowView));
}

function request() {
  return rows.map((r) => ({ ...r, step: r.scope === "step" ? r.step : null }));
}

function showVerdict(verdict) {
  const words = document.getElementById("words");
  words.replaceChildren(...verdict.words.map((w) => el("li", { text: w })));
  document.getElementById("no-words").hidden = verdict.words.length > 0;
  document.getElementById("prefs-text").textContent = verdict.text;
  const warnings = document.getElementById("warnings");
  warnings.replaceChildren(...verdict.warnings.map((w) => el("div", { class: "message note", text: w })));
  document.querySelectorAll(".row").forEach((node) => {
    node.classList.remove("invalid");
    node.querySelector(".field-error").hidden = true;
    node.querySelectorAll(".invalid").forEach((f) => f.classList.remove("invalid"));
  });
  const general = [];
  for (const error of verdict.errors) {
    const node = error.row === null ? null : document.querySelector(`.row[data-row="${error.row}"]`);
    if (!node) { general.push(error); continue; }
    node.classList.add("invalid");
    const box = node.querySelector(".field-error");
    box.hidden = false;
    box.textContent = error.message + (error.hint ? ` (${error.hint})` : "");
    const input = node.querySelector(`[name="${error.field}"]`);
    if (input) input.classList.add("invalid");
  }
  showMessage(document.getElementById("message"), general[0] || null);
}

async function check() {
  const mine = ++checking;
  const { ok, data } = await api("POST", "/api/prefs/check", { rows: request() });
  if (mine !== checking) return;             // a later change is already being checked
  if (!ok) { showMessage(document.getElementById("message"), data.error); return; }
  showVerdict(data);
}

async function save() {
  const filename = document.getElementById("filename");
  const saved = document.getElementById("saved");
  saved.hidden = true;
  filename.classList.remove("invalid");
  const { data } = await api("POST", "/api/prefs/save", { rows: request(), filename: filename.value });
  if (data.error) {
    if (data.error.field === "filename") filename.classList.add("invalid");
    showMessage(document.getElementById("message"), data.error);
    return;
  }
  showVerdict(data);
  if (!data.saved) return;
  showMessage(saved, { message: `Saved as ${data.saved} in ${task.out_dir}. ` +
    `Plan with it here, or: ipu plan ${task.file} --prefs ${task.out_dir}/${data.saved}` }, "note");
  document.getElementById("to-run").href = `/run?prefs=${encodeURIComponent(data.saved)}`;
}

window.addEventListener("DOMContentLoaded", async () => {
  try {
    task = await loadTask();
  } catch (err) {
    showMessage(document.getElementById("message"), err);
    return;
  }
  if (!task.types.length) {
    showMessage(document.getElementById("message"),
      { message: "this task has no object with a property that changes, so there is nothing to prefer" });
    document.getElementById("add-row").disabled = true;
  }
  document.getElementById("add-row").addEventListener("click", () => { rows.push(blankRow()); render(); check(); });
  document.getElementById("save").addEventListener("click", save);
  render();
  check();
});
