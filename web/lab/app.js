// The lab's page (docs/serve.md): four pages behind one header. Simulate, Ride and Studies
// talk to the server's JSON API; Report shows the static report. The URL's hash names the
// page and, for Simulate, carries the scenario (#simulate?input.force=82&model=linear).
import { SimulatePage } from "./simulate.js";
import { RidePage } from "./ride.js";
import { StudiesPage } from "./studies.js";

const status = document.getElementById("status");

// POST or GET JSON; an error body ({error: {kind, key, message}}) becomes a thrown Error
// carrying it. `signal` (an AbortController's) drops the request.
export async function api(path, body, signal) {
  const init = body === undefined ? {} : { method: "POST", headers: { "content-type": "application/json" }, body: JSON.stringify(body) };
  if (signal) init.signal = signal;
  const r = await fetch("api/" + path, init);
  const text = await r.text();
  let data = null;
  try { data = text ? JSON.parse(text) : null; } catch (e) { data = text; }
  if (!r.ok) {
    const err = new Error(data && data.error ? data.error.message : `${r.status} ${text.slice(0, 200)}`);
    err.body = data && data.error;
    throw err;
  }
  return data;
}

export function say(text, bad) {
  status.textContent = text;
  status.classList.toggle("error", !!bad);
}

export function el(tag, attrs, parent) {
  const e = document.createElement(tag);
  for (const k in attrs || {}) {
    if (k === "text") e.textContent = attrs[k]; else e.setAttribute(k, attrs[k]);
  }
  if (parent) parent.appendChild(e);
  return e;
}

export function download(name, text, type) {
  const a = el("a", { href: URL.createObjectURL(new Blob([text], { type: type || "text/plain" })), download: name });
  document.body.appendChild(a);
  a.click();
  a.remove();
}

// The page named in the hash, and its query (the scenario of Simulate).
export function route() {
  const h = location.hash.replace(/^#/, "");
  const [page, query] = h.split("?");
  return { page: page || "simulate", params: new URLSearchParams(query || "") };
}

const pages = {};
let keys = null;

async function show() {
  const { page, params } = route();
  for (const a of document.querySelectorAll("header nav a")) a.classList.toggle("on", a.dataset.page === page);
  for (const s of document.querySelectorAll(".page")) s.hidden = s.id !== "page-" + page;
  if (page === "report") {
    const f = document.getElementById("report-frame");
    if (!f.src) f.src = "report/";
    return;
  }
  if (!pages[page]) {
    const make = { simulate: SimulatePage, ride: RidePage, studies: StudiesPage }[page];
    if (!make) return;
    pages[page] = new make({ keys });
    await pages[page].ready;
  }
  if (pages[page].enter) pages[page].enter(params);
}

async function main() {
  window.dicycleLab = { pages, ready: false };
  try {
    keys = await api("keys");
  } catch (e) {
    say("the server did not answer /api/keys: " + e.message, true);
    return;
  }
  window.addEventListener("hashchange", () => { show().catch((e) => say(e.message, true)); });
  await show();
  window.dicycleLab.ready = true;
}

main().catch((e) => { say(e.message, true); console.error(e); });
