// A reader's session: calibration, training with feedback, then every case of every block.
// The server decides what comes next and records each answer before the page moves on; the
// page keeps nothing a closed window would lose (docs/readers.md).
"use strict";

const token = new URLSearchParams(location.search).get("t") || "";
const $ = (id) => document.getElementById(id);
let study = null, state = null, mode = "sbs", swap = false;
let shownAt = 0, limitTimer = null, busy = false;

function api(path, options) {
  const sep = path.includes("?") ? "&" : "?";
  return fetch(path + sep + "t=" + encodeURIComponent(token), options).then(async (r) => {
    const body = await r.json().catch(() => ({error: "HTTP " + r.status}));
    if (!r.ok) throw new Error(body.error || ("HTTP " + r.status));
    return body;
  });
}

function setState(s) { document.body.dataset.state = s; }
function show(id) {
  for (const s of ["calibration", "reading", "finished"]) $(s).hidden = s !== id;
}
function message(text) { $("message").textContent = text || ""; }

// A case image's gray levels, exactly as the PNG holds them (no color management).
const images = new Map();
async function grayOf(caseId, eye) {
  const key = caseId + "/" + eye;
  if (images.has(key)) return images.get(key);
  const r = await fetch("/api/image?case=" + encodeURIComponent(caseId) + "&eye=" + eye +
                        "&t=" + encodeURIComponent(token));
  if (!r.ok) throw new Error("image " + key + ": HTTP " + r.status);
  const bitmap = await createImageBitmap(await r.blob(),
      {colorSpaceConversion: "none", premultiplyAlpha: "none"});
  const c = document.createElement("canvas");
  c.width = bitmap.width; c.height = bitmap.height;
  const ctx = c.getContext("2d", {colorSpace: "srgb", willReadFrequently: true});
  ctx.drawImage(bitmap, 0, 0);
  const rgba = ctx.getImageData(0, 0, c.width, c.height).data;
  const gray = new Uint8Array(c.width * c.height);
  for (let i = 0; i < gray.length; ++i) gray[i] = rgba[4 * i];
  images.set(key, gray);
  return gray;
}

// Draws composed pixels one image pixel per device pixel, the canvas's top-left corner on a
// device pixel (an even device row, for the row-interleaved mode's parity).
function paint(canvas, composed) {
  const dpr = window.devicePixelRatio || 1;
  canvas.width = composed.width;
  canvas.height = composed.height;
  canvas.style.width = composed.width / dpr + "px";
  canvas.style.height = composed.height / dpr + "px";
  canvas.style.transform = "";
  const ctx = canvas.getContext("2d", {colorSpace: "srgb"});
  ctx.putImageData(new ImageData(composed.rgba, composed.width, composed.height), 0, 0);
  const r = canvas.getBoundingClientRect();
  const left = r.left * dpr, top = r.top * dpr;
  let dx = Math.round(left) - left, dy = Math.round(top) - top;
  if (Math.round(top) % 2 !== 0) dy += 1;
  if (Math.round(left) % 2 !== 0) dx += 1;
  if (dx !== 0 || dy !== 0) canvas.style.transform = `translate(${dx / dpr}px, ${dy / dpr}px)`;
}

function blank(canvas) {
  const ctx = canvas.getContext("2d");
  ctx.fillStyle = "#000";
  ctx.fillRect(0, 0, canvas.width, canvas.height);
}

// ---- calibration ------------------------------------------------------------------------

function patternEye(eye) {
  const w = study.width, h = study.height;
  const c = document.createElement("canvas");
  c.width = w; c.height = h;
  const ctx = c.getContext("2d");
  ctx.fillStyle = "rgb(40,40,40)";
  ctx.fillRect(0, 0, w, h);
  ctx.fillStyle = "#fff";
  ctx.font = `bold ${Math.max(10, Math.floor(h / 6))}px sans-serif`;
  ctx.textAlign = "center";
  ctx.fillText(eye === "left" ? "LEFT" : "RIGHT", eye === "left" ? w * 0.3 : w * 0.7, h * 0.35);
  // One line, its left half in the left image and its right half in the right: unbroken when
  // the rows are aligned.
  const y = Math.floor(h * 0.6);
  ctx.fillRect(eye === "left" ? 0 : Math.floor(w / 2), y, Math.ceil(w / 2), 2);
  // A frame in both: the two must fuse into one.
  ctx.strokeStyle = "#aaa";
  ctx.strokeRect(2.5, 2.5, w - 5, h - 5);
  const rgba = ctx.getImageData(0, 0, w, h).data;
  const gray = new Uint8Array(w * h);
  for (let i = 0; i < gray.length; ++i) gray[i] = rgba[4 * i];
  return gray;
}

function drawRamp() {
  // 18 steps from black to white, and 5 % patches on black and 95 % on white.
  const steps = 18, sw = 40, h = 48;
  const c = $("ramp");
  const composed = {width: steps * sw + 2 * 3 * sw, height: h,
                    rgba: new Uint8ClampedArray((steps * sw + 6 * sw) * h * 4)};
  const W = composed.width;
  for (let y = 0; y < h; ++y) {
    for (let x = 0; x < W; ++x) {
      let v;
      if (x < steps * sw) {
        v = Math.round(255 * Math.floor(x / sw) / (steps - 1));
      } else {
        const px = x - steps * sw, dark = px < 3 * sw;
        const inner = (px % (3 * sw)) >= sw && (px % (3 * sw)) < 2 * sw && y >= 12 && y < h - 12;
        v = dark ? (inner ? 13 : 0) : (inner ? 242 : 255);
      }
      const i = 4 * (x + W * y);
      composed.rgba[i] = composed.rgba[i + 1] = composed.rgba[i + 2] = v;
      composed.rgba[i + 3] = 255;
    }
  }
  paint(c, composed);
}

function drawPattern() {
  const left = patternEye("left"), right = patternEye("right");
  paint($("pattern"), compose(mode, left, mode === "2d" ? left : right, study.width,
                              study.height, swap));
  $("calibration-hint").textContent = MODES[mode];
}

function calibration() {
  setState("calibration");
  show("calibration");
  const select = $("mode");
  if (!select.options.length) {
    for (const [m, text] of Object.entries(MODES)) {
      const o = document.createElement("option");
      o.value = m; o.textContent = text;
      select.appendChild(o);
    }
  }
  const saved = sessionStorage.getItem("stereobs-mode");
  if (saved && MODES[saved]) mode = saved;
  swap = sessionStorage.getItem("stereobs-swap") === "1";
  select.value = mode;
  $("swap").checked = swap;
  select.onchange = () => { mode = select.value; drawPattern(); };
  $("swap").onchange = () => { swap = $("swap").checked; drawPattern(); };
  drawPattern();
  drawRamp();
  $("start").onclick = () => {
    message("");
    sessionStorage.setItem("stereobs-mode", mode);
    sessionStorage.setItem("stereobs-swap", swap ? "1" : "0");
    next();
  };
}

// ---- reading ----------------------------------------------------------------------------

function cueBoxes(modality) {
  if (!study.cue) return null;
  const b = study.cue_boxes;
  if (modality === "stereo") return [b.left, b.right];
  const one = modality === "left" ? b.left : b.right;
  return [one, one];
}

// The pair a modality shows: both eyes' images, or one eye's image to both eyes.
async function pairOf(caseId, modality) {
  let left, right;
  if (modality === "stereo") {
    left = await grayOf(caseId, "left");
    right = await grayOf(caseId, "right");
  } else {
    left = right = await grayOf(caseId, modality);
  }
  const cues = cueBoxes(modality);
  if (cues) {
    left = Uint8Array.from(left);
    drawCue(left, study.width, study.height, cues[0]);
    if (modality === "stereo") {
      right = Uint8Array.from(right);
      drawCue(right, study.width, study.height, cues[1]);
    } else {
      right = left;
    }
  }
  return [left, right];
}

async function display(caseId, modality) {
  const [left, right] = await pairOf(caseId, modality);
  paint($("view"), compose(mode, left, right, study.width, study.height, swap));
}

function startLimit() {
  clearTimeout(limitTimer);
  if (!study.time_limit_s) return;
  limitTimer = setTimeout(() => {
    blank($("view"));
    $("reading-hint").textContent = "Time is up: the images are hidden. Give your answer.";
    document.body.dataset.timedOut = "1";
  }, study.time_limit_s * 1000);
}

function ratingControls() {
  const box = $("rating-controls");
  if (box.childElementCount) return;
  if (study.scale === "1-5") {
    const labels = ["1 surely absent", "2", "3", "4", "5 surely present"];
    labels.forEach((text, i) => {
      const b = document.createElement("button");
      b.className = "rating";
      b.dataset.rating = String(i + 1);
      b.textContent = text;
      b.onclick = () => answer(i + 1);
      box.appendChild(b);
    });
  } else {
    const s = document.createElement("input");
    s.type = "range"; s.min = "0"; s.max = "100"; s.step = "1"; s.value = "50"; s.id = "slider";
    const v = document.createElement("span");
    v.id = "slider-value"; v.textContent = "50";
    s.oninput = () => { v.textContent = s.value; };
    const b = document.createElement("button");
    b.id = "submit-rating"; b.textContent = "Submit";
    b.onclick = () => answer(Number(s.value));
    box.append("absent ", s, " present ", v, " ", b);
  }
}

async function next() {
  try {
    state = await api("/api/state");
  } catch (e) {
    message("Cannot reach the study server (" + e.message + "). Your answers so far are " +
            "saved; reload this page when it is back.");
    setState("offline");
    return;
  }
  if (state.done || !state.next) {
    setState("finished");
    show("finished");
    return;
  }
  const n = state.next;
  if (n.modality === "stereo" && mode === "2d") {
    // A plain monitor cannot show the stereo block: back to the set-up, with the reason.
    calibration();
    message("The next block is stereo: choose a stereo presentation, not 2D.");
    return;
  }
  show("reading");
  $("feedback").hidden = true;
  $("reading-hint").textContent = "";
  document.body.dataset.timedOut = "";
  const phase = n.phase === "training" ? "Training" : "Reading";
  const what = n.modality === "stereo" ? "stereo" : n.modality + " eye only (2D)";
  $("progress").textContent = `${phase}, ${what}: ${n.index} of ${n.of}`;
  $("title").textContent = "stereobs reader study: " + state.reader;
  setState("loading");
  if (study.task === "2afc") {
    $("rating-controls").hidden = true;
    $("afc-controls").hidden = false;
    for (const b of document.querySelectorAll("button.choice")) {
      b.disabled = true;
      b.onclick = () => answer(Number(b.dataset.choice));
    }
    $("next-interval").disabled = false;
    await display(n.cases[0], n.modality);
    $("next-interval").onclick = async () => {
      $("next-interval").disabled = true;
      await display(n.cases[1], n.modality);
      for (const b of document.querySelectorAll("button.choice")) b.disabled = false;
      startLimit();
      document.body.dataset.interval = "2";
    };
    document.body.dataset.interval = "1";
  } else {
    $("afc-controls").hidden = true;
    $("rating-controls").hidden = false;
    ratingControls();
    if ($("slider")) { $("slider").value = "50"; $("slider-value").textContent = "50"; }
    await display(n.cases[0], n.modality);
  }
  shownAt = performance.now();
  startLimit();
  busy = false;
  document.body.dataset.item = n.item;
  document.body.dataset.modality = n.modality;
  setState("reading");
}

async function answer(value) {
  if (busy || document.body.dataset.state !== "reading") return;
  busy = true;
  clearTimeout(limitTimer);
  const n = state.next;
  const body = {phase: n.phase, modality: n.modality, item: n.item,
                response_ms: Math.round(performance.now() - shownAt), mode: mode,
                swap_eyes: swap};
  body[study.task === "2afc" ? "choice" : "rating"] = value;
  setState("sending");
  let reply;
  try {
    reply = await api("/api/answer", {method: "POST", headers: {"Content-Type": "application/json"},
                                      body: JSON.stringify(body)});
  } catch (e) {
    // Not recorded: the page asks the server what is next, and never moves on by itself.
    message("The answer was not recorded: " + e.message);
    busy = false;
    return next();
  }
  message("");
  if (reply.feedback) {
    const f = reply.feedback;
    $("feedback-text").textContent = study.task === "2afc"
        ? `The signal was in interval ${f.signal_interval}: your answer was ` +
          (f.correct ? "right." : "wrong.")
        : (f.truth === 1 ? "The signal was present." : "The signal was absent.");
    $("feedback").hidden = false;
    setState("feedback");
    $("continue").onclick = () => { setState("loading"); next(); };
    return;
  }
  next();
}

document.addEventListener("keydown", (e) => {
  if (study && study.task === "rating" && study.scale === "1-5" && /^[1-5]$/.test(e.key))
    answer(Number(e.key));
});

(async function start() {
  try {
    study = await api("/api/study");
  } catch (e) {
    message("Cannot open the study: " + e.message);
    setState("error");
    return;
  }
  calibration();
})();
