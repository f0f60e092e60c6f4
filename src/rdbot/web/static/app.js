// The dashboard: log-in, the live socket, the staff view (plan, robot, orders) and the patient view.

import { language, setLanguage, statusWord, t } from "./i18n.js";
import { FloorPlan } from "./map.js";

const KEYS = ["1", "2", "3", "A", "4", "5", "6", "B", "7", "8", "9", "C", "*", "0", "#", "D"];
const MAX_ALERTS = 3; // banners on screen at once; every alert is also in the event log
const $ = (id) => document.getElementById(id);

const app = {
  me: null,
  socket: null,
  snapshot: {},
  codes: new Map(), // order id -> code, from order_code messages
  typed: "",
  plan: null,
  retry: 500,
  events: [], // newest first: {at, say}, `say()` words the event in the current language
};

// ---- talking to the server ------------------------------------------------------------------

async function api(method, path, body) {
  const options = { method, headers: {} };
  if (body instanceof URLSearchParams) {
    options.body = body;
  } else if (body !== undefined) {
    options.headers["Content-Type"] = "application/json";
    options.body = JSON.stringify(body);
  }
  const response = await fetch(path, options);
  const data = await response.json().catch(() => ({ ok: false, msg: response.statusText }));
  return { status: response.status, data, retryAfter: response.headers.get("Retry-After") };
}

function send(message) {
  if (app.socket && app.socket.readyState === WebSocket.OPEN) app.socket.send(JSON.stringify(message));
}

function connect() {
  const scheme = location.protocol === "https:" ? "wss" : "ws";
  const socket = new WebSocket(`${scheme}://${location.host}/ws`);
  app.socket = socket;
  socket.onopen = () => {
    app.retry = 500;
    setLink(true);
  };
  socket.onmessage = (event) => handle(JSON.parse(event.data));
  socket.onclose = (event) => {
    setLink(false);
    if (app.socket !== socket) return;
    app.socket = null;
    if (event.code === 4401) {
      showLogin();
    } else if (app.me) {
      setTimeout(connect, app.retry);
      app.retry = Math.min(app.retry * 2, 8000);
    }
  };
}

function setLink(up) {
  const link = $("link");
  link.dataset.i18n = up ? "online" : "offline";
  link.textContent = t(link.dataset.i18n);
  link.classList.toggle("up", up);
}

// ---- messages from the robot ----------------------------------------------------------------

const HANDLERS = {
  hello: (m) => {
    app.me = { ...app.me, role: m.role, name: m.name, room: m.room, simulation: m.simulation };
    showRobot();
  },
  map_info: (m) => {
    app.plan.load(m);
    fillRooms(m.rooms);
  },
  snapshot: (m) => applySnapshot(m),
  robot_pos: (m) => {
    Object.assign(app.snapshot, { x: m.x, y: m.y, angle: m.angle });
    app.plan.update({ x: m.x, y: m.y, angle: m.angle, truth: m.truth });
    $("position").textContent = position(m);
  },
  robot_status: (m) => {
    app.snapshot.state = m.state;
    renderRobot();
    refreshStatus();
  },
  status_update: (m) => {
    if (m.state) app.snapshot.state = m.state;
    log(() => orderEvent(m.order, statusWord(m.order.status)));
    refreshStatus();
  },
  order_code: (m) => {
    app.codes.set(m.id, m.code);
    renderMine();
  },
  order_queued: (m) => log(() => orderEvent(m.order, t("queued_at", { n: m.position }))),
  robot_busy: (m) => alertBox(m.msg),
  delivery_confirmed: (m) => {
    log(() => orderEvent(m.order, statusWord("delivered")));
    if (app.me.role === "patient") $("mine-status").textContent = t("delivered");
    refreshStatus();
  },
  alert: (m) => alertBox(m.msg),
  error: (m) => toast(`${t("refused")}: ${m.msg}`),
  ack: (m) => {
    const said = { kitchen_loaded: "ack_loaded", order_cancelled: "ack_cancelled" }[m.request];
    if (!["keypad", "hello", "ping"].includes(m.request)) toast(t(said ?? "done"));
  },
};

function handle(message) {
  const handler = HANDLERS[message.action];
  if (handler) handler(message);
}

async function refreshStatus() {
  const { status, data } = await api("GET", "/status");
  if (status === 200) applySnapshot(data);
}

function applySnapshot(snapshot) {
  app.snapshot = snapshot;
  const sim = snapshot.sim ?? {};
  app.plan.update({
    x: snapshot.x, y: snapshot.y, angle: snapshot.angle, path: snapshot.path ?? [],
    truth: sim.truth, people: sim.people ?? [],
  });
  renderRobot();
  renderQueue();
  renderMine();
}

// ---- rendering ------------------------------------------------------------------------------

function position(p) {
  return p.x === undefined || p.x === null ? "-" : `${p.x.toFixed(2)} m, ${p.y.toFixed(2)} m, ${Math.round(p.angle)}°`;
}

function duration(seconds) {
  if (seconds === null || seconds === undefined) return "-";
  return seconds < 90 ? t("seconds", { s: Math.round(seconds) }) : t("minutes", { m: Math.round(seconds / 60) });
}

function renderRobot() {
  const s = app.snapshot;
  $("state").textContent = s.state ? t(s.state) : "-";
  $("state").dataset.state = s.state ?? "";
  const battery = s.battery;
  $("battery").value = battery ?? 0;
  $("battery-text").textContent = battery === null || battery === undefined ? "?" : `${battery} %`;
  $("position").textContent = position(s);
  const sensors = s.sensors;
  $("sensors").textContent = sensors ? `L ${sensors.left} · R ${sensors.right} · F ${sensors.front} · B ${sensors.back}` : "-";
  $("tray").textContent = s.button === undefined ? "-" : t(s.button ? "tray_on" : "tray_off");
  $("hatch").textContent = s.hatch ? t(s.hatch === "open" ? "hatch_open" : "hatch_locked") : "-";
  $("hatch").classList.toggle("open", s.hatch === "open");
  $("eta").textContent = duration(s.eta_s);
  $("loaded").disabled = s.state !== "WAITING_LOADING";
  $("loaded").classList.toggle("attention", s.state === "WAITING_LOADING");
  const keypad = app.me?.simulation && s.state === "WAITING_DELIVERY";
  $("keypad-card").hidden = !keypad;
}

function renderQueue() {
  const list = $("queue");
  list.replaceChildren();
  const orders = [app.snapshot.order, ...(app.snapshot.queue ?? [])].filter(Boolean);
  $("queue-empty").hidden = orders.length > 0;
  orders.forEach((order, index) => {
    const item = document.createElement("li");
    const label = document.createElement("span");
    label.id = `order-${order.id}`;
    const code = order.code ?? app.codes.get(order.id);
    const parts = [order.room, statusWord(order.status)];
    if (index > 0) parts.push(t("queued_at", { n: index }));
    if (code) parts.push(t("code_label", { code }));
    const id = document.createElement("small");
    id.className = "order-id";
    id.textContent = order.id;
    label.append(parts.join(" · "), " ", id);
    const cancel = document.createElement("button");
    cancel.type = "button";
    cancel.textContent = t("cancel");
    cancel.dataset.i18n = "cancel";
    cancel.setAttribute("aria-describedby", label.id);
    cancel.onclick = () => send({ action: "order_cancelled", id: order.id });
    item.append(label, cancel);
    list.append(item);
  });
}

function renderMine() {
  if (app.me?.role !== "patient") return;
  const s = app.snapshot;
  const order = s.order;
  const code = order ? order.code ?? app.codes.get(order.id) : null;
  $("my-code").textContent = code ?? "-";
  $("code-hint").hidden = !code || s.state === "WAITING_DELIVERY"; // then the status line says it
  const status = $("mine-status");
  if (!order) {
    if (status.textContent !== t("delivered")) status.textContent = t("none_for_you");
    return;
  }
  status.textContent = mySentence(s, order);
}

function mySentence(s, order) {
  if (s.queue_position > 0) return t("mine_queued", { n: s.queue_position });
  if (s.state === "GOING_TO_KITCHEN" || s.state === "WAITING_LOADING") return t("mine_kitchen");
  if (s.state === "GOING_TO_ROOM") return t("mine_coming");
  if (s.state === "WAITING_DELIVERY") return s.hatch === "open" ? t("take_tray") : t("type_code");
  return statusWord(order.status);
}

function orderEvent(order, what) {
  return `${order.room}: ${what} (${order.id})`;
}

function fillRooms(rooms) {
  const select = $("order-room");
  select.replaceChildren(...rooms.map((room) => new Option(room.name, room.name)));
}

function log(say) {
  const newest = app.events[0];
  if (newest && newest.say() === say()) return; // the same news twice in a row is said once
  app.events.unshift({ at: new Date(), say });
  app.events.length = Math.min(app.events.length, 50);
  renderLog();
}

function renderLog() {
  $("log").replaceChildren(...app.events.map((event) => {
    const item = document.createElement("li");
    item.textContent = `${event.at.toLocaleTimeString(language())} ${event.say()}`;
    return item;
  }));
}

function renderWarnings() {
  const defaults = app.me?.defaults ?? { staff: [], pin_rooms: 0 };
  const what = defaults.staff.map((name) => t("default_staff", { name }));
  if (defaults.pin_rooms) what.push(t("default_pins", { n: defaults.pin_rooms }));
  $("warnings").hidden = what.length === 0;
  $("warnings").textContent = what.length ? t("defaults_warning", { what: what.join(", ") }) : "";
}

function alertBox(text) {
  const box = document.createElement("div");
  box.className = "alert";
  const words = document.createElement("span");
  words.textContent = `${new Date().toLocaleTimeString(language())} ${t("alert")}: ${text}`;
  const close = document.createElement("button");
  close.type = "button";
  close.textContent = "×";
  close.setAttribute("aria-label", t("dismiss"));
  close.onclick = () => box.remove();
  box.append(words, close);
  $("alerts").prepend(box);
  while ($("alerts").children.length > MAX_ALERTS) $("alerts").lastChild.remove(); // older ones: the log
  log(() => `${t("alert")}: ${text}`);
}

function toast(text) {
  const note = document.createElement("div");
  note.className = "toast";
  note.setAttribute("role", "status");
  note.textContent = text;
  $("toasts").append(note);
  setTimeout(() => note.remove(), 4000);
}

// ---- views ----------------------------------------------------------------------------------

function showLogin() {
  app.me = null;
  $("login-view").hidden = false;
  $("robot-view").hidden = true;
  $("logout").hidden = true;
  $("link").hidden = true; // no socket before logging in: "offline" would only alarm
  $("who").textContent = "";
  $("warnings").hidden = true;
}

function showRobot() {
  const me = app.me;
  $("login-view").hidden = true;
  $("robot-view").hidden = false;
  $("logout").hidden = false;
  $("link").hidden = false;
  $("who").textContent = me.role === "patient" ? `${t("room")} ${me.room}` : me.name;
  document.body.classList.toggle("is-staff", me.role !== "patient");
  document.body.classList.toggle("is-patient", me.role === "patient");
  document.body.classList.toggle("is-sim", Boolean(me.simulation));
  app.plan.highlight = me.role === "patient" ? me.room : null;
  renderWarnings();
  renderRobot();
}

async function start() {
  const { status, data } = await api("GET", "/me");
  if (status !== 200) {
    showLogin();
    return;
  }
  app.me = data;
  await loadCodes();
  showRobot();
  connect();
}

async function loadCodes() {
  // The codes of open orders (staff: every room's; a patient: their own), so a reload keeps them.
  const { status, data } = await api("GET", "/orders");
  if (status !== 200) return;
  for (const order of data.orders ?? []) if (order.code) app.codes.set(order.id, order.code);
}

async function logIn(role, form) {
  const { status, data, retryAfter } = await api("POST", `/auth?role=${role}`, new URLSearchParams(new FormData(form)));
  if (status === 200) {
    $("login-error").textContent = "";
    form.reset();
    await start();
  } else if (status === 429) {
    $("login-error").textContent = t("too_many", { s: retryAfter ?? "?" });
  } else {
    $("login-error").textContent = `${t("bad_login")}: ${data.msg}`;
  }
}

function buildKeypad() {
  const pad = $("keypad");
  for (const key of KEYS) {
    const button = document.createElement("button");
    button.type = "button";
    button.textContent = key;
    button.setAttribute("aria-label", `Key ${key}`);
    button.onclick = () => {
      if (/[0-9]/.test(key)) app.typed = (app.typed + key).slice(0, 6);
      if (key === "#" || key === "*") app.typed = "";
      $("keypad-typed").textContent = "•".repeat(app.typed.length);
      send({ action: "keypad", key });
    };
    pad.append(button);
  }
}

function wire() {
  $("lang").value = language();
  setLanguage(language());
  $("lang").onchange = (event) => {
    setLanguage(event.target.value);
    if (app.me) showRobot();
    renderQueue();
    renderMine();
    renderLog();
    app.plan.draw();
  };
  $("staff-login").onsubmit = (event) => {
    event.preventDefault();
    logIn("staff", event.target);
  };
  $("patient-login").onsubmit = (event) => {
    event.preventDefault();
    logIn("patient", event.target);
  };
  $("logout").onclick = async () => {
    await api("POST", "/logout");
    const socket = app.socket;
    app.socket = null;
    if (socket) socket.close();
    showLogin();
  };
  $("order-form").onsubmit = async (event) => {
    event.preventDefault();
    const room = $("order-room").value;
    const { status, data } = await api("POST", "/orders", { room });
    toast(status === 201 ? `${t("ordered")}: ${data.order.id} (${room})` : `${t("refused")}: ${data.msg}`);
    if (status === 201) refreshStatus();
  };
  $("loaded").onclick = () => send({ action: "kitchen_loaded" });
  buildKeypad();
  app.plan = new FloorPlan($("plan"));
}

wire();
start();
