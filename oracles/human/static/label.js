// The labelling page's plain JavaScript: the labeller id, posting answers, keyboard shortcuts.
"use strict";

const labellerBox = () => document.getElementById("labeller");

function labeller() {
  return (labellerBox().value || "").trim();
}

function setStatus(text, isError) {
  const box = document.getElementById(isError ? "error" : "status");
  const other = document.getElementById(isError ? "status" : "error");
  other.textContent = "";
  box.textContent = text;  // textContent: server messages are shown as text, never as HTML
}

// Every request carries the server's secret token: in the URL for pages and clips, in a
// header for the API (a header also keeps other sites' pages from sending the request).
function withToken(path) {
  return `${path}?token=${encodeURIComponent(window.LABEL_TOKEN)}`;
}

function api(path, options) {
  const opts = options || {};
  opts.headers = Object.assign({}, opts.headers, {[window.TOKEN_HEADER]: window.LABEL_TOKEN});
  opts.credentials = "same-origin";
  return fetch(path, opts);
}

async function goNext() {
  const r = await api("/api/next");
  const data = await r.json();
  window.location.href = withToken(data.query_id ? data.url : "/");
}

let busy = false;
async function submitAnswer(answer) {
  if (busy) return;
  if (!labeller()) {
    setStatus("Type your labeller id first, in the box \u201cYour labeller id\u201d at the top right.", true);
    labellerBox().focus();
    return;
  }
  busy = true;
  setStatus("Saving...", false);
  try {
    const r = await api(`/api/answer/${window.QUERY_ID}`, {
      method: "POST",
      headers: {"Content-Type": "application/json"},
      body: JSON.stringify({labeller: labeller(), answer: answer}),
    });
    const data = await r.json();
    if (!r.ok) {
      setStatus(`Not saved (${r.status}): ${data.error}`, true);
      busy = false;
      if (r.status === 409) setTimeout(goNext, 1500);  // someone else answered it first
      return;
    }
    document.body.dataset.saved = String(data.seq);
    setStatus(`Saved (answer #${data.seq}). Loading the next query...`, false);
    setTimeout(goNext, 300);
  } catch (err) {
    setStatus(`Not saved: the labelling server did not answer (${err}). Try again.`, true);
    busy = false;
  }
}

function typing(ev) {
  const t = ev.target;
  return t && (t.tagName === "TEXTAREA" || t.tagName === "INPUT" || t.tagName === "SELECT");
}

// keys: {key: function}; shortcuts are ignored while typing in a text field.
function shortcuts(keys) {
  document.addEventListener("keydown", (ev) => {
    if (typing(ev) || ev.ctrlKey || ev.metaKey || ev.altKey) return;
    const f = keys[ev.key];
    if (f) {
      ev.preventDefault();
      f();
    }
  });
}

function replay(id) {
  const v = document.getElementById(id);
  v.currentTime = 0;
  v.play();
}

document.addEventListener("DOMContentLoaded", () => {
  const box = labellerBox();
  box.value = localStorage.getItem("prefenvs-labeller") || box.value;
  const fromUrl = new URLSearchParams(window.location.search).get("labeller");
  // a ?labeller= link names the person for the whole session, not only its first page
  if (fromUrl) { box.value = fromUrl; localStorage.setItem("prefenvs-labeller", fromUrl.trim()); }
  // say plainly where the id goes while there is none (a URL without &labeller=)
  const hint = () => { document.getElementById("labeller-hint").hidden = Boolean(labeller()); };
  box.addEventListener("input", () => { localStorage.setItem("prefenvs-labeller", labeller()); hint(); });
  hint();
});
