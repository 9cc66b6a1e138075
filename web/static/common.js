// Shared by both pages: JSON requests to the app, and small DOM helpers. No framework,
// no build step, nothing fetched from elsewhere.
"use strict";

async function api(method, url, body) {
  const options = { method, headers: {} };
  if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  let response;
  try {
    response = await fetch(url, options);
  } catch (err) {
    return { ok: false, status: 0, data: { error: { message: "the ipu server does not answer: is `ipu serve` still running?" } } };
  }
  let data;
  try {
    data = await response.json();
  } catch (err) {
    data = { error: { message: `the server sent no JSON (status ${response.status})` } };
  }
  return { ok: response.ok, status: response.status, data };
}

// An element with attributes and children; text is always set as text, never as HTML.
function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [key, value] of Object.entries(attrs)) {
    if (value === null || value === undefined || value === false) continue;
    if (key === "text") node.textContent = value;
    else if (key.startsWith("on")) node.addEventListener(key.slice(2), value);
    else node.setAttribute(key, value === true ? "" : value);
  }
  for (const child of children) if (child) node.append(child);
  return node;
}

function svgEl(tag, attrs = {}) {
  const node = document.createElementNS("http://www.w3.org/2000/svg", tag);
  for (const [key, value] of Object.entries(attrs)) node.setAttribute(key, value);
  return node;
}

// One message in a page's message area: the error's text and hint, or a note.
function showMessage(box, error, kind = "error") {
  box.replaceChildren();
  if (!error) { box.hidden = true; return; }
  box.hidden = false;
  box.className = `message ${kind}`;
  box.append(el("span", { text: error.message || String(error) }));
  if (error.hint) box.append(el("span", { class: "hint", text: ` (${error.hint})` }));
}

function optionList(select, values, chosen) {
  select.replaceChildren(...values.map(([value, label]) =>
    el("option", { value, text: label, selected: value === chosen })));
}

function sleep(ms) { return new Promise((resolve) => setTimeout(resolve, ms)); }

async function loadTask() {
  const { ok, data } = await api("GET", "/api/task");
  if (!ok) throw new Error(data.error.message);
  document.getElementById("task-name").textContent = data.task;
  const params = Object.entries(data.params).map(([k, v]) => `${k}=${v}`).join(", ");
  document.getElementById("task-params").textContent = params ? `(${params})` : "";
  return data;
}
