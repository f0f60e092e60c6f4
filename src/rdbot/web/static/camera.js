// The phone camera page: the back camera's frames, 640 px wide, posted to /camera/frame at 2-5 per
// second (never more than one in flight, slower when the answers are slow), and the answer drawn
// over the live preview: each marker's outline, id and range, and whether the robot applied it.

const WORDS = {
  en: {
    title: "R.D camera", language: "Language", starting: "starting", live: "live", offline: "offline",
    seen: "Markers in sight", none: "No marker in sight.", applied: "applied", ignored: "not in the plan",
    refused: "refused", rate: "{fps} frames/s · {ms} ms a frame",
    hint: "Point the back camera at a printed marker; the robot takes its position from it.",
    insecure: "The camera needs HTTPS: open this page at https://… (see `rdbot certs make` in docs/web.md).",
    denied: "No camera: {why}. Allow the camera for this page, then reload it.",
    login: "Not allowed: log in as staff on the dashboard first, or open the link with the camera token.",
  },
  fr: {
    title: "Caméra R.D", language: "Langue", starting: "démarrage", live: "en direct", offline: "hors ligne",
    seen: "Marqueurs en vue", none: "Aucun marqueur en vue.", applied: "appliqué", ignored: "hors du plan",
    refused: "refusé", rate: "{fps} images/s · {ms} ms par image",
    hint: "Dirigez la caméra arrière vers un marqueur imprimé : le robot en déduit sa position.",
    insecure: "La caméra exige HTTPS : ouvrez cette page en https://… (voir `rdbot certs make` dans docs/web.md).",
    denied: "Pas de caméra : {why}. Autorisez la caméra pour cette page, puis rechargez-la.",
    login: "Accès refusé : connectez-vous d'abord au tableau de bord (personnel), ou ouvrez le lien avec le jeton caméra.",
  },
};
const WIDTH = 640;
const FASTEST_MS = 200; // 5 frames/s
const SLOWEST_MS = 500; // 2 frames/s

let lang = localStorage.getItem("rd-lang") in WORDS ? localStorage.getItem("rd-lang") : "en";
const token = new URLSearchParams(location.search).get("token");
const $ = (id) => document.getElementById(id);
let last = null; // the newest answer, redrawn in the new language

function t(key, values = {}) {
  return WORDS[lang][key].replace(/\{(\w+)\}/g, (_, name) => values[name]);
}

function translate() {
  document.documentElement.lang = lang;
  $("lang").value = lang;
  for (const node of document.querySelectorAll("[data-i18n]")) node.textContent = t(node.dataset.i18n);
  if (last) show(last);
}

function problem(text) {
  $("problem").textContent = text;
  $("problem").hidden = !text;
}

function status(key) {
  $("link").dataset.i18n = key;
  $("link").textContent = t(key);
  $("link").classList.toggle("up", key === "live");
}

async function grab(video, canvas) {
  const height = Math.round((video.videoHeight / video.videoWidth) * WIDTH);
  canvas.width = WIDTH;
  canvas.height = height;
  canvas.getContext("2d").drawImage(video, 0, 0, WIDTH, height);
  return new Promise((resolve) => canvas.toBlob(resolve, "image/jpeg", 0.85));
}

async function send(blob) {
  const headers = { "Content-Type": "image/jpeg" };
  if (token) headers.Authorization = `Bearer ${token}`;
  const response = await fetch("/camera/frame", { method: "POST", body: blob, headers, credentials: "same-origin" });
  const body = await response.json().catch(() => ({ ok: false, msg: response.statusText }));
  return { status: response.status, body };
}

function show(answer) {
  const list = $("markers");
  list.replaceChildren();
  if (!answer.markers.length) {
    const item = document.createElement("li");
    item.className = "none";
    item.textContent = t("none");
    list.append(item);
  }
  for (const m of answer.markers) {
    const item = document.createElement("li");
    item.dataset.id = m.id;
    const id = document.createElement("span");
    id.className = "id";
    id.textContent = `#${m.id}`;
    const range = document.createElement("span");
    range.textContent = `${m.range_m.toFixed(2)} m · ${Math.round(m.bearing_deg)}°`;
    const verdict = document.createElement("span");
    verdict.className = m.applied ? "applied" : "ignored";
    verdict.textContent = t(m.applied ? "applied" : "ignored");
    item.append(id, range, verdict);
    list.append(item);
  }
  draw(answer);
}

function draw(answer) {
  const canvas = $("overlay");
  const box = canvas.getBoundingClientRect();
  const ratio = window.devicePixelRatio || 1;
  canvas.width = Math.round(box.width * ratio);
  canvas.height = Math.round(box.height * ratio);
  const g = canvas.getContext("2d");
  g.clearRect(0, 0, canvas.width, canvas.height);
  const scale = canvas.width / answer.size[0];
  g.lineWidth = 3 * ratio;
  g.font = `bold ${16 * ratio}px system-ui, sans-serif`;
  for (const m of answer.markers) {
    const colour = m.applied ? "#2ecc40" : "#ff9800";
    g.strokeStyle = colour;
    g.beginPath();
    m.corners.forEach(([x, y], i) => (i ? g.lineTo(x * scale, y * scale) : g.moveTo(x * scale, y * scale)));
    g.closePath();
    g.stroke();
    const [x, y] = m.corners[0];
    const label = `#${m.id} ${m.range_m.toFixed(2)} m${m.applied ? " ✓" : ""}`;
    const width = g.measureText(label).width;
    g.fillStyle = "rgba(0, 0, 0, 0.65)";
    g.fillRect(x * scale, y * scale - 24 * ratio, width + 10 * ratio, 22 * ratio);
    g.fillStyle = colour;
    g.fillText(label, x * scale + 5 * ratio, y * scale - 7 * ratio);
  }
}

async function run(video) {
  const canvas = document.createElement("canvas");
  let period = FASTEST_MS;
  let times = [];
  for (;;) {
    const started = performance.now();
    try {
      const answer = await send(await grab(video, canvas));
      if (answer.status === 401 || answer.status === 403) {
        problem(t("login"));
        status("offline");
        return;
      }
      if (answer.body.ok) {
        last = answer.body;
        show(answer.body);
        problem("");
        status("live");
      } else {
        problem(`${t("refused")}: ${answer.body.msg}`);
      }
    } catch (error) {
      status("offline");
    }
    const took = performance.now() - started;
    period = Math.min(SLOWEST_MS, Math.max(FASTEST_MS, 2 * took)); // the answers' pace, within 2-5 frames/s
    times = [...times.slice(-9), took];
    const mean = times.reduce((a, b) => a + b, 0) / times.length;
    $("rate").textContent = t("rate", { fps: (1000 / period).toFixed(1), ms: Math.round(mean) });
    await new Promise((resolve) => setTimeout(resolve, Math.max(0, period - took)));
  }
}

async function start() {
  translate();
  $("lang").addEventListener("change", () => {
    lang = $("lang").value;
    localStorage.setItem("rd-lang", lang);
    translate();
  });
  if (!window.isSecureContext || !navigator.mediaDevices) {
    problem(t("insecure"));
    status("offline");
    return;
  }
  const video = $("preview");
  try {
    video.srcObject = await navigator.mediaDevices.getUserMedia({
      audio: false, video: { facingMode: { ideal: "environment" }, width: { ideal: 1280 } },
    });
  } catch (error) {
    problem(t("denied", { why: error.message || error.name }));
    status("offline");
    return;
  }
  await video.play();
  if (!video.videoWidth) await new Promise((resolve) => video.addEventListener("loadedmetadata", resolve, { once: true }));
  run(video);
}

start();
