// Heat maps as inline SVG: one <rect class="cell"> per matrix cell with its
// value in a <title> (hover), a log colour scale with a legend, zero cells in
// grey and null cells hatched as "not service load". No data is put into
// markup as HTML: every label is set as text.

const SVG = "http://www.w3.org/2000/svg";
// ColorBrewer YlGnBu (light = small, dark = large), from its second step so
// that the smallest positive value stands apart from the grey of zero
const STOPS = ["#edf8b1", "#c7e9b4", "#7fcdbb", "#41b6c4", "#1d91c0", "#225ea8",
  "#253494", "#081d58"];
const ZERO = "#eceff3";
const CELL_W = 28;
const CELL_H = 22;
const LEFT = 60;
const TOP = 18;
const RIGHT = 6;
const LEGEND_H = 54;
let serial = 0;

function svg(tag, attrs = {}, text) {
  const node = document.createElementNS(SVG, tag);
  for (const [k, v] of Object.entries(attrs)) node.setAttribute(k, String(v));
  if (text !== undefined) node.textContent = text;
  return node;
}

function hexRgb(hex) {
  return [1, 3, 5].map((i) => parseInt(hex.slice(i, i + 2), 16));
}

/** The colour of t in [0, 1] on the scale. */
export function colour(t) {
  const x = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
  const i = Math.min(Math.floor(x), STOPS.length - 2);
  const a = hexRgb(STOPS[i]);
  const b = hexRgb(STOPS[i + 1]);
  const f = x - i;
  const rgb = a.map((v, k) => Math.round(v + (b[k] - v) * f));
  return `rgb(${rgb.join(",")})`;
}

export function formatValue(x) {
  if (x === null || x === undefined) return "–";
  if (x === 0) return "0";
  const abs = Math.abs(x);
  if (abs >= 1e6 || abs < 1e-2) return x.toExponential(2);
  return new Intl.NumberFormat("en", { maximumSignificantDigits: 4 }).format(x);
}

function hatch(defs, id, background, line) {
  const p = svg("pattern", { id, width: 6, height: 6, patternUnits: "userSpaceOnUse",
    patternTransform: "rotate(45)" });
  if (background) p.append(svg("rect", { width: 6, height: 6, fill: background }));
  p.append(svg("line", { x1: 0, y1: 0, x2: 0, y2: 6, stroke: line, "stroke-width": 2 }));
  defs.append(p);
  return `url(#${id})`;
}

/**
 * A heat map in a <figure>: `values` rows x cols (numbers or null), `rows` and
 * `cols` the axis labels, `rowTitle`/`colTitle` the axis names, `unit` what a
 * value is ("s" or "damage score"), `rowName(label)` how a row reads in a tooltip.
 * `mask` (optional, same shape, true = not service load of `maskNote`) hatches
 * cells over their colour, for a customer's seconds outside a matrix's range.
 */
export function heatmap({ values, rows, cols, rowTitle, colTitle, unit, rowName, mask,
  maskNote, kind }) {
  const id = `hm${++serial}`;
  const nRows = rows.length;
  const nCols = cols.length;
  const width = LEFT + nCols * CELL_W + RIGHT;
  const gridBottom = TOP + nRows * CELL_H;
  const height = gridBottom + 34 + LEGEND_H;
  const root = svg("svg", { viewBox: `0 0 ${width} ${height}`, class: "heatmap-svg",
    role: "img", "data-kind": kind || "", "aria-label": `${rowTitle} × ${colTitle}, ${unit}` });
  const defs = svg("defs");
  root.append(defs);
  const nullFill = hatch(defs, `${id}-null`, "#ffffff", "#b4bcc6");
  const maskFill = hatch(defs, `${id}-mask`, null, "rgba(17,24,39,0.55)");

  const flat = values.flat();
  const positive = flat.filter((v) => v !== null && v > 0);
  const lo = positive.length ? Math.min(...positive) : 1;
  const hi = positive.length ? Math.max(...positive) : 1;
  const span = Math.log10(hi) - Math.log10(lo);
  const t = (v) => (span > 0 ? (Math.log10(v) - Math.log10(lo)) / span : 1);
  const hasNull = flat.some((v) => v === null);
  const hasMask = Boolean(mask) && mask.flat().some(Boolean);

  root.append(svg("text", { x: LEFT - 6, y: TOP - 6, class: "axis-title", "text-anchor": "end" },
    rowTitle));
  const grid = svg("g", { class: "cells" });
  for (let i = 0; i < nRows; i++) {
    root.append(svg("text", { x: LEFT - 6, y: TOP + i * CELL_H + CELL_H / 2 + 4,
      class: "tick", "text-anchor": "end" }, String(rows[i])));
    for (let j = 0; j < nCols; j++) {
      const v = values[i][j];
      const fill = v === null ? nullFill : v > 0 ? colour(t(v)) : ZERO;
      const x = LEFT + j * CELL_W;
      const y = TOP + i * CELL_H;
      let label = `${rowName(rows[i])}, ${cols[j]} m/s: `;
      label += v === null ? "not service load (no damage score)" : `${formatValue(v)} ${unit}`;
      const masked = hasMask && mask[i][j];
      if (masked) label += ` — not service load in ${maskNote}`;
      const cell = svg("rect", { x: x + 0.5, y: y + 0.5, width: CELL_W - 1, height: CELL_H - 1,
        fill, class: v === null ? "cell null" : "cell", "data-row": i, "data-col": j,
        "data-label": label });
      cell.append(svg("title", {}, label));
      grid.append(cell);
      if (masked) {
        grid.append(svg("rect", { x: x + 0.5, y: y + 0.5, width: CELL_W - 1,
          height: CELL_H - 1, fill: maskFill, class: "mask", "pointer-events": "none" }));
      }
    }
  }
  root.append(grid);
  for (let j = 0; j < nCols; j++) {
    root.append(svg("text", { x: LEFT + j * CELL_W + CELL_W / 2, y: gridBottom + 14,
      class: "tick", "text-anchor": "middle" }, String(cols[j])));
  }
  root.append(svg("text", { x: LEFT + (nCols * CELL_W) / 2, y: gridBottom + 29,
    class: "axis-title", "text-anchor": "middle" }, colTitle));
  legend(root, defs, id, { y: gridBottom + 40, width, lo, hi, positive: positive.length > 0,
    unit, nullFill: hasNull ? nullFill : null, maskFill: hasMask ? maskFill : null, maskNote });

  const figure = document.createElement("figure");
  figure.className = "heatmap";
  const readout = document.createElement("figcaption");
  readout.className = "readout";
  const idle = "Hover a cell for its value.";
  readout.textContent = idle;
  root.addEventListener("mouseover", (e) => {
    const label = e.target.getAttribute && e.target.getAttribute("data-label");
    if (label) readout.textContent = label;
  });
  root.addEventListener("mouseleave", () => { readout.textContent = idle; });
  figure.append(root, readout);
  return figure;
}

function legend(root, defs, id, { y, width, lo, hi, positive, unit, nullFill, maskFill,
  maskNote }) {
  const g = svg("g", { class: "legend", transform: `translate(${LEFT},${y})` });
  const grad = svg("linearGradient", { id: `${id}-grad`, x1: 0, x2: 1, y1: 0, y2: 0 });
  STOPS.forEach((c, k) => grad.append(svg("stop",
    { offset: k / (STOPS.length - 1), "stop-color": c })));
  defs.append(grad);
  let x = 0;
  g.append(svg("rect", { x, y: 0, width: 14, height: 12, fill: ZERO, class: "swatch" }));
  g.append(svg("text", { x: x + 7, y: 26, class: "tick", "text-anchor": "middle" }, "0"));
  x += 24;
  const barW = Math.max(80, Math.min(140, width - LEFT - RIGHT - 180));
  if (positive) {
    g.append(svg("rect", { x, y: 0, width: barW, height: 12, fill: `url(#${id}-grad)`,
      class: "swatch" }));
    g.append(svg("text", { x, y: 26, class: "tick", "text-anchor": "start" }, formatValue(lo)));
    g.append(svg("text", { x: x + barW, y: 26, class: "tick", "text-anchor": "end" },
      formatValue(hi)));
    g.append(svg("text", { x: x + barW / 2, y: 41, class: "tick muted", "text-anchor": "middle" },
      lo < hi ? `${unit} (log scale)` : unit));
  } else {
    g.append(svg("text", { x, y: 10, class: "tick muted" }, `no ${unit === "s" ? "seconds" : "values"}`));
  }
  x += barW + 12;
  if (nullFill) {
    g.append(svg("rect", { x, y: 0, width: 14, height: 12, fill: nullFill, class: "swatch" }));
    g.append(svg("text", { x: x + 18, y: 10, class: "tick" }, "not service load"));
  } else if (maskFill) {
    g.append(svg("rect", { x, y: 0, width: 14, height: 12, fill: maskFill, class: "swatch" }));
    g.append(svg("text", { x: x + 18, y: 10, class: "tick" }, "not service load in"));
    g.append(svg("text", { x: x + 18, y: 24, class: "tick" }, maskNote));
  }
  root.append(g);
}
