// The dashboard's words in English (the default) and French; `t(key)` picks the current language.

const WORDS = {
  en: {
    offline: "offline", online: "live", language: "Language", logout: "Log out",
    welcome: "Log in to the delivery robot", staff: "Staff", patient: "Patient",
    username: "Username", password: "Password", room: "Room", pin: "PIN", login: "Log in",
    floor_plan: "Floor plan", estimated: "estimated pose", true_pose: "true pose", people: "people",
    path: "planned path", robot: "Robot", state: "State", battery: "Battery", position: "Position",
    sensors: "Sensors (cm)", tray: "Tray", hatch: "Hatch", eta: "ETA", loaded: "Loaded",
    new_order: "New delivery", order: "Order", queue: "Deliveries", no_orders: "No delivery under way.",
    cancel: "Cancel", my_delivery: "My delivery", none_for_you: "No delivery for your room yet.",
    my_code: "My code", keypad: "Keypad (simulation)", events: "Events",
    tray_on: "on board", tray_off: "none", hatch_open: "open", hatch_locked: "locked",
    queued_at: "waiting, position {n}",
    bad_login: "Log-in failed", too_many: "Too many attempts: try again in {s} s",
    delivered: "Delivered. Enjoy your meal!", take_tray: "The hatch is open: take your tray.",
    type_code: "The robot is at your door: type your code, then *.", ordered: "Order sent",
    done: "Done", refused: "Refused", alert: "Alert", seconds: "{s} s", minutes: "{m} min",
    MISSION_IDLE: "idle", GOING_TO_KITCHEN: "going to the kitchen", WAITING_LOADING: "waiting to be loaded",
    GOING_TO_ROOM: "going to the room", WAITING_DELIVERY: "waiting for the code",
    RETURNING_HOME: "returning home", NEEDS_CHARGE: "needs charging", HELD: "held: staff must check the tray",
    queued: "queued", active: "in progress", loaded_status: "loaded", delivered_status: "delivered",
    cancelled: "cancelled", failed: "failed", kitchen: "Kitchen", code_label: "code {code}",
    dismiss: "Dismiss", ack_loaded: "Loading confirmed: the robot leaves", ack_cancelled: "Delivery cancelled",
    defaults_warning: "Demonstration defaults in force: {what}. Change them with `rdbot users` before real use.",
    default_staff: "staff {name}", default_pins: "PIN of {n} rooms",
    mine_queued: "Your delivery is in the queue: {n} before it.",
    mine_kitchen: "Your meal is being prepared in the kitchen.",
    mine_coming: "The robot is on its way to your room.",
    code_hint: "Type this code on the robot's keypad when it arrives, then *.",
  },
  fr: {
    offline: "hors ligne", online: "en direct", language: "Langue", logout: "Se déconnecter",
    welcome: "Connexion au robot de livraison", staff: "Personnel", patient: "Patient",
    username: "Identifiant", password: "Mot de passe", room: "Chambre", pin: "Code PIN",
    login: "Se connecter", floor_plan: "Plan de l'étage", estimated: "position estimée",
    true_pose: "position réelle", people: "personnes", path: "trajet prévu", robot: "Robot",
    state: "État", battery: "Batterie", position: "Position", sensors: "Capteurs (cm)", tray: "Plateau",
    hatch: "Trappe", eta: "Arrivée", loaded: "Chargé", new_order: "Nouvelle livraison", order: "Commander",
    queue: "Livraisons", no_orders: "Aucune livraison en cours.", cancel: "Annuler",
    my_delivery: "Ma livraison", none_for_you: "Aucune livraison pour votre chambre.", my_code: "Mon code",
    keypad: "Clavier (simulation)", events: "Événements", tray_on: "à bord", tray_off: "absent",
    hatch_open: "ouverte", hatch_locked: "verrouillée",
    queued_at: "en attente, position {n}", bad_login: "Échec de connexion",
    too_many: "Trop d'essais : réessayez dans {s} s", delivered: "Livré. Bon appétit !",
    take_tray: "La trappe est ouverte : prenez votre plateau.",
    type_code: "Le robot est à votre porte : tapez votre code puis *.", ordered: "Commande envoyée",
    done: "Fait", refused: "Refusé", alert: "Alerte", seconds: "{s} s", minutes: "{m} min",
    MISSION_IDLE: "au repos", GOING_TO_KITCHEN: "va en cuisine", WAITING_LOADING: "attend le chargement",
    GOING_TO_ROOM: "va à la chambre", WAITING_DELIVERY: "attend le code", RETURNING_HOME: "rentre à la base",
    NEEDS_CHARGE: "doit se recharger", HELD: "en attente : vérifier le plateau", queued: "en attente", active: "en cours",
    loaded_status: "chargée", delivered_status: "livrée", cancelled: "annulée", failed: "échouée",
    kitchen: "Cuisine", code_label: "code {code}", dismiss: "Fermer",
    ack_loaded: "Chargement confirmé : le robot part", ack_cancelled: "Livraison annulée",
    defaults_warning: "Identifiants de démonstration actifs : {what}. Changez-les avec `rdbot users` avant un usage réel.",
    default_staff: "personnel {name}", default_pins: "code PIN de {n} chambres",
    mine_queued: "Votre livraison est dans la file : {n} avant elle.",
    mine_kitchen: "Votre repas est en préparation en cuisine.",
    mine_coming: "Le robot est en route vers votre chambre.",
    code_hint: "Tapez ce code sur le clavier du robot à son arrivée, puis *.",
  },
};

let current = localStorage.getItem("rd-lang") in WORDS ? localStorage.getItem("rd-lang") : "en";

export function language() {
  return current;
}

export function setLanguage(lang) {
  current = lang in WORDS ? lang : "en";
  localStorage.setItem("rd-lang", current);
  document.documentElement.lang = current;
  for (const el of document.querySelectorAll("[data-i18n]")) {
    el.textContent = t(el.dataset.i18n);
  }
}

export function t(key, values = {}) {
  const text = WORDS[current][key] ?? WORDS.en[key] ?? key;
  return text.replace(/\{(\w+)\}/g, (_, name) => String(values[name] ?? ""));
}

export function statusWord(status) {
  const key = { loaded: "loaded_status", delivered: "delivered_status" }[status] ?? status;
  return t(key);
}
