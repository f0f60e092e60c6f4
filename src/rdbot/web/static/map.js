// The floor plan on a canvas: walls (the server's PNG), markers, rooms, path, people and the robot.

import { t } from "./i18n.js";

const GAP = 7; // CSS pixels between a marker and its label

export class FloorPlan {
  constructor(canvas) {
    this.canvas = canvas;
    this.info = null;
    this.image = null;
    this.state = {};
    this.highlight = null; // a room drawn larger, e.g. the patient's own
    new ResizeObserver(() => this.draw()).observe(canvas.parentElement);
  }

  load(info) {
    this.info = info;
    const image = new Image();
    image.onload = () => {
      this.image = image;
      this.draw();
    };
    image.src = info.image.url;
  }

  update(state) {
    this.state = { ...this.state, ...state };
    this.draw();
  }

  draw() {
    const { canvas, info } = this;
    if (!info) return;
    const box = canvas.parentElement.getBoundingClientRect();
    // At the top of the page the plan and its legend fit the window; further down, one scrolls anyway.
    const top = Math.min(canvas.getBoundingClientRect().top + window.scrollY, window.innerHeight * 0.2);
    const maxHeight = window.innerHeight - top - 48;
    const scale = Math.min((box.width - 24) / info.width_m, maxHeight / info.height_m);
    const ratio = window.devicePixelRatio || 1;
    canvas.style.width = `${Math.round(info.width_m * scale)}px`;
    canvas.style.height = `${Math.round(info.height_m * scale)}px`;
    canvas.width = Math.round(info.width_m * scale * ratio);
    canvas.height = Math.round(info.height_m * scale * ratio);
    const ctx = canvas.getContext("2d");
    ctx.setTransform(scale * ratio, 0, 0, scale * ratio, 0, 0); // metres from here on
    ctx.fillStyle = "#fafafa";
    ctx.fillRect(0, 0, info.width_m, info.height_m);
    if (this.image) {
      const img = info.image;
      ctx.imageSmoothingEnabled = true; // averaging keeps thin walls visible when scaled down
      ctx.imageSmoothingQuality = "high";
      ctx.drawImage(this.image, 0, 0, img.width * img.meters_per_pixel, img.height * img.meters_per_pixel);
    }
    const px = 1 / scale; // one CSS pixel, in metres
    this.#markers(ctx, px);
    this.#path(ctx, px);
    this.#people(ctx, px);
    const { x, y, angle, truth } = this.state;
    if (truth) this.#robot(ctx, px, truth, "#888", false);
    if (x !== undefined && x !== null) this.#robot(ctx, px, { x, y, angle }, "#0b5cad", true);
  }

  #markers(ctx, px) {
    // Rooms and the kitchen are named; corridor waypoints are small grey squares (their ids mean
    // nothing on a ward). A label goes right of its marker, else left, above or below: wherever
    // it stays inside the plan and clear of the labels already drawn.
    const rooms = new Map(this.info.rooms.map((room) => [room.marker_id, room.name]));
    const placed = [];
    ctx.textBaseline = "middle";
    for (const marker of this.info.markers) {
      const kitchen = marker.id === this.info.kitchen_marker;
      const name = kitchen ? t("kitchen") : rooms.get(marker.id);
      const mine = name !== undefined && name === this.highlight;
      ctx.fillStyle = mine ? "#0b5cad" : kitchen ? "#b35c00" : name ? "#2e7d32" : "#999";
      const side = (mine ? 12 : kitchen ? 9 : name ? 6 : 4) * px;
      ctx.fillRect(marker.x - side / 2, marker.y - side / 2, side, side);
      if (!name) continue;
      ctx.font = `${mine ? "bold " : ""}${(mine ? 14 : 11) * px}px sans-serif`;
      const box = this.#labelBox(ctx, px, marker, name, placed);
      placed.push(box);
      ctx.fillText(name, box.x, box.y + box.h / 2);
    }
  }

  #labelBox(ctx, px, marker, text, placed) {
    const w = ctx.measureText(text).width;
    const h = 12 * px;
    const gap = GAP * px;
    const candidates = [
      { x: marker.x + gap, y: marker.y - h / 2 },
      { x: marker.x - gap - w, y: marker.y - h / 2 },
      { x: marker.x - w / 2, y: marker.y - gap - h },
      { x: marker.x - w / 2, y: marker.y + gap },
    ].map((c) => ({ ...c, w, h }));
    const inside = (b) => b.x >= 0 && b.y >= 0 && b.x + b.w <= this.info.width_m && b.y + b.h <= this.info.height_m;
    const clear = (b) => placed.every((o) => b.x >= o.x + o.w || o.x >= b.x + b.w || b.y >= o.y + o.h || o.y >= b.y + b.h);
    return candidates.find((b) => inside(b) && clear(b)) ?? candidates.find(inside) ?? candidates[0];
  }

  #path(ctx, px) {
    const path = this.state.path ?? [];
    if (path.length < 2) return;
    ctx.strokeStyle = "#2e7d32";
    ctx.lineWidth = 2 * px;
    ctx.setLineDash([6 * px, 4 * px]);
    ctx.beginPath();
    ctx.moveTo(path[0][0], path[0][1]);
    for (const [x, y] of path.slice(1)) ctx.lineTo(x, y);
    ctx.stroke();
    ctx.setLineDash([]);
  }

  #people(ctx, px) {
    ctx.fillStyle = "#e65100";
    for (const person of this.state.people ?? []) {
      ctx.beginPath();
      ctx.arc(person.x, person.y, 5 * px, 0, 2 * Math.PI);
      ctx.fill();
    }
  }

  #robot(ctx, px, pose, colour, filled) {
    const radius = Math.max(0.25, 7 * px);
    const heading = ((pose.angle ?? 0) * Math.PI) / 180;
    ctx.beginPath();
    ctx.arc(pose.x, pose.y, radius, 0, 2 * Math.PI);
    ctx.lineWidth = 2 * px;
    ctx.strokeStyle = colour;
    if (filled) {
      ctx.fillStyle = colour;
      ctx.fill();
    }
    ctx.stroke();
    ctx.beginPath();
    ctx.moveTo(pose.x, pose.y);
    ctx.lineTo(pose.x + 2 * radius * Math.cos(heading), pose.y + 2 * radius * Math.sin(heading));
    ctx.stroke();
  }
}
