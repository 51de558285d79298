// The fleet dashboard: the ranking per load (design-relevant customer
// highlighted, percentile and matrix statistic adjustable, median first), the
// customer list, a customer's heat maps, profile download and replay command,
// and the stored damage matrices (every series: load and statistic).
// Plain DOM; every value from the API is set as text, never parsed as HTML.

import {
  ApiError, SERVICE_URL, clearToken, getBlob, getJson, getToken, seg, setToken,
} from "./api.js";
import { $, el, hours, km, safeName, shQuote, when } from "./dom.js";
import { formatValue, heatmap } from "./heatmap.js";

const MAX_RANKING_ROWS = 200;
const MAX_CUSTOMER_ROWS = 500;
const PAGE = 10000; // the API's largest page of customers
const DEFAULT_LOADS = 8; // ticked at first; the API takes up to MAX_LOADS per question
const MAX_LOADS = 32;
const G_MPS2 = 9.81; // g of the lateral and longitudinal axes (onboard.histograms)
const KINDS = ["vertical", "lateral", "longitudinal"];

const state = {
  series: [], // newest matrix of every series (load, statistic): GET /v1/damage-matrices
  matrices: [], // those of the chosen statistic, one per load: what the ranking uses
  loads: null, // Set of selected loads; null until the matrices are known
  rankings: [], // the last ranking answer's `rankings`
  customers: [],
  selected: null, // vehicle_id shown in the detail panel
  matrixKey: null, // "load/statistic" of the series shown in the matrices panel
  seq: { ranking: 0, customer: 0 },
};

function showMessage(text, kind = "error") {
  const box = $("message");
  box.textContent = text;
  box.className = `message ${kind}`;
  box.hidden = false;
}

function clearMessage() {
  $("message").hidden = true;
  $("message").textContent = "";
}

function fail(err) {
  if (err instanceof ApiError) {
    showMessage(err.message, err.auth ? "error auth-error" : "error");
    if (err.auth) setConnection("token refused", "bad");
    if (err.status === 401) clearToken();
  } else {
    showMessage(`The dashboard failed: ${err.message}`);
    console.error(err);
  }
}

function setConnection(text, kind = "") {
  const c = $("connection");
  c.textContent = text;
  c.className = `connection ${kind}`;
}

// ---- connect -------------------------------------------------------------------

async function connect() {
  clearMessage();
  setConnection("connecting…");
  try {
    await loadMatrices();
    await Promise.all([loadRanking(), loadCustomers()]);
    setConnection(`connected · ${state.customers.length} customers · ` +
      `${state.matrices.length} loads`, "ok");
    if (state.selected) await showCustomer(state.selected);
  } catch (err) {
    fail(err);
  }
}

// ---- damage matrices -----------------------------------------------------------

function statistic() {
  return $("statistic").value;
}

function seriesKey(m) {
  return `${m.load}/${m.statistic}`;
}

async function loadMatrices() {
  const doc = await getJson("damage-matrices");
  state.series = doc.matrices.slice();
  state.matrices = state.series.filter((m) => m.statistic === statistic())
    .sort((a, b) => a.load.localeCompare(b.load));
  const known = new Set(state.matrices.map((m) => m.load));
  if (state.loads === null || !state.loads.size) {
    state.loads = new Set([...known].slice(0, DEFAULT_LOADS));
  }
  state.loads = new Set([...state.loads].filter((l) => known.has(l)));
  renderLoads();
  renderMatrices();
}

function renderLoads() {
  const box = $("loads");
  box.replaceChildren(el("legend", {}, `Loads (newest stored ${statistic()} matrix of each)`));
  if (!state.matrices.length) {
    const stored = state.series.length ? `No ${statistic()} damage matrices stored ` +
      "(choose another statistic above, or an admin imports them" : "No damage matrices " +
      "stored yet (an admin imports them";
    box.append(el("span", { class: "hint" }, `${stored} with "motoprofile fleet matrices ` +
      "import matrices/*.json\")."));
    return;
  }
  for (const m of state.matrices) {
    const input = el("input", { type: "checkbox", value: m.load, onchange: onLoadsChanged });
    input.checked = state.loads.has(m.load);
    box.append(el("label", { class: "check" }, input, ` ${m.load} `,
      el("span", { class: "tag" }, m.matrix.kind)));
  }
}

function onLoadsChanged() {
  state.loads = new Set([...$("loads").querySelectorAll("input:checked")].map((i) => i.value));
  loadRanking().catch(fail);
  if (state.selected) showCustomer(state.selected); // its maps hatch the ticked matrices' nulls
}

function renderMatrices() {
  const body = $("matrices").tBodies[0];
  body.replaceChildren();
  if (!state.series.length) {
    body.append(el("tr", {}, el("td", { colspan: 6, class: "hint" }, "none stored")));
    $("map-matrix").replaceChildren();
    return;
  }
  if (!state.series.some((m) => seriesKey(m) === state.matrixKey)) {
    const first = state.matrices[0] || state.series[0];
    state.matrixKey = seriesKey(first);
  }
  for (const m of state.series) {
    const key = seriesKey(m);
    const row = el("tr", { dataset: { load: m.load, statistic: m.statistic },
      class: key === state.matrixKey ? "selected" : "" },
    el("td", {}, el("button", { type: "button", class: "link",
      onclick: () => { state.matrixKey = key; renderMatrices(); } }, m.load)),
    el("td", {}, m.matrix.kind), el("td", { class: "num" }, m.version),
    el("td", {}, m.statistic), el("td", {}, when(m.created_at)),
    el("td", { class: "source", title: m.matrix.source || "" }, m.matrix.source || "–"));
    body.append(row);
  }
  const m = state.series.find((x) => seriesKey(x) === state.matrixKey);
  const box = $("map-matrix");
  box.replaceChildren(el("h3", {}, `${m.load}: damage score per cell (v${m.version}, ` +
    `${m.matrix.statistic})`), heatmap({ ...axes(m.matrix.kind, m.matrix.rows,
    m.matrix.speed_bins_mps), values: m.matrix.values, unit: "damage score", kind: "matrix" }));
}

function axes(kind, rows, speeds) {
  if (kind === "vertical") {
    return { rows, cols: speeds, rowTitle: "class", colTitle: "speed (m/s)",
      rowName: (r) => `Class ${r}` };
  }
  if (kind === "longitudinal") {
    // rows in m/s^2 (-1 g braking .. +1 g), shown in g as the axis is built
    return { rows: rows.map((a) => (Number(a) / G_MPS2).toFixed(1)), cols: speeds,
      rowTitle: "g", colTitle: "speed (m/s)",
      rowName: (r) => (Number(r) < 0 ? `Braking ${-Number(r)} g` : `Accelerating ${r} g`) };
  }
  return { rows: rows.map((c) => Number(c).toPrecision(3)), cols: speeds,
    rowTitle: "1/m", colTitle: "speed (m/s)", rowName: (r) => `Curvature ${r} 1/m` };
}

// ---- ranking -------------------------------------------------------------------

function percentile() {
  const input = $("percentile");
  const p = Number(input.value);
  if (input.value === "" || !Number.isFinite(p) || p <= 0 || p > 100) return null;
  return p;
}

async function loadRanking() {
  const box = $("rankings");
  const seq = ++state.seq.ranking;
  const p = percentile();
  if (!state.matrices.length) {
    box.replaceChildren(el("p", { class: "hint" }, "No ranking without a damage matrix."));
    return;
  }
  if (!state.loads.size) {
    box.replaceChildren(el("p", { class: "hint" }, "Tick at least one load."));
    return;
  }
  if (state.loads.size > MAX_LOADS) {
    box.replaceChildren(el("p", { class: "hint warn" },
      `Tick at most ${MAX_LOADS} loads at once (${state.loads.size} are ticked).`));
    return;
  }
  if (p === null) {
    box.replaceChildren(el("p", { class: "hint warn" },
      "The percentile must be a number above 0 and at most 100."));
    return;
  }
  const params = new URLSearchParams();
  for (const m of state.matrices) if (state.loads.has(m.load)) params.append("load", m.load);
  params.set("percentile", String(p));
  params.set("statistic", statistic());
  params.set("per_1000_km", String($("per-km").checked));
  box.classList.add("loading");
  const doc = await getJson("ranking", params).finally(() => {
    if (seq === state.seq.ranking) box.classList.remove("loading");
  });
  if (seq !== state.seq.ranking) return; // a newer question is on its way
  state.rankings = doc.rankings;
  box.replaceChildren(renderDesignPerKind(doc.rankings), ...doc.rankings.map(renderRanking));
  if (state.selected) renderCustomerScores();
}

function renderDesignPerKind(rankings) {
  // the design-relevant customer of each kind: that of the kind's first ranked load
  const items = [];
  for (const kind of KINDS) {
    const r = rankings.find((x) => x.kind === kind);
    if (!r || !r.design_relevant) continue;
    items.push(el("li", { dataset: { kind, vehicle: r.design_relevant.vehicle_id } },
      el("span", { class: "tag" }, kind), ` ${r.load}: `,
      el("button", { type: "button", class: "link strong",
        onclick: () => showCustomer(r.design_relevant.vehicle_id) },
      r.design_relevant.vehicle_id)));
  }
  return el("div", { class: "design-per-kind" },
    el("h3", {}, `Design-relevant per kind at P${percentile()}`),
    items.length ? el("ul", {}, ...items) : el("p", { class: "hint" }, "No customers yet."));
}

function renderRanking(r) {
  const design = r.design_relevant;
  const block = el("div", { class: "ranking", dataset: { load: r.load,
    percentile: String(r.percentile), statistic: r.statistic,
    design: design ? design.vehicle_id : "" } });
  const unit = r.per_1000_km ? "per 1000 km" : "";
  const head = el("div", { class: "ranking-head" },
    el("h3", {}, r.load, " ", el("span", { class: "tag" }, r.kind)),
    el("span", { class: "meta" }, `matrix v${r.matrix_version} (${r.statistic}) · ` +
      `${r.customer_count} customers · ${r.uncovered_seconds} s not service load`));
  block.append(head);
  if (design) {
    block.append(el("p", { class: "design-line" }, `Design-relevant at P${r.percentile}: `,
      el("button", { type: "button", class: "link strong",
        onclick: () => showCustomer(design.vehicle_id) }, design.vehicle_id),
      ` · rank ${design.rank} of ${r.customer_count} · score ${formatValue(design.damage_score)}`));
  } else {
    block.append(el("p", { class: "hint" }, "No customers yet."));
    return block;
  }
  const table = el("table", { class: "data ranking-table" }, el("thead", {}, el("tr", {},
    el("th", { class: "num" }, "rank"), el("th", {}, "vehicle_id"),
    el("th", { class: "num" }, `damage score ${unit}`.trim()),
    el("th", { class: "num", title: "seconds in cells without a damage score" }, "uncov. s"),
    el("th", { class: "num" }, "km"))));
  const body = el("tbody");
  const ranked = r.customers.slice().sort((a, b) => a.rank - b.rank);
  const shown = ranked.slice(0, MAX_RANKING_ROWS);
  const row = (c) => {
    const isDesign = c.vehicle_id === design.vehicle_id;
    const tr = el("tr", { dataset: { vehicle: c.vehicle_id }, class: [
      isDesign ? "design-relevant" : "", c.vehicle_id === state.selected ? "selected" : "",
    ].join(" ").trim() },
    el("td", { class: "num" }, c.rank),
    el("td", {}, el("button", { type: "button", class: "link",
      onclick: () => showCustomer(c.vehicle_id) }, c.vehicle_id),
    isDesign ? el("span", { class: "badge" }, `P${r.percentile}`) : ""),
    el("td", { class: "num", title: c.problem || String(c.damage_score) },
      formatValue(c.damage_score)),
    el("td", { class: "num" }, c.uncovered_seconds), el("td", { class: "num" }, km(c.distance_m)));
    if (isDesign) tr.title = "design-relevant customer";
    return tr;
  };
  shown.forEach((c) => body.append(row(c)));
  if (ranked.length > shown.length) {
    body.append(el("tr", { class: "gap" }, el("td", { colspan: 5 },
      `… ${ranked.length - shown.length} more`)));
    const d = ranked.find((c) => c.vehicle_id === design.vehicle_id);
    if (d && d.rank > MAX_RANKING_ROWS) body.append(row(d));
  }
  table.append(body);
  block.append(table);
  return block;
}

// ---- customers -----------------------------------------------------------------

async function loadCustomers() {
  const all = [];
  let after = null;
  do {
    const params = new URLSearchParams({ limit: String(PAGE) });
    if (after !== null) params.set("after", after);
    const page = await getJson("customers", params);
    all.push(...page.customers);
    after = page.next_after;
  } while (after !== null);
  state.customers = all;
  renderCustomers();
}

function renderCustomers() {
  const filter = $("customer-filter").value.trim().toLowerCase();
  const list = state.customers.filter((c) => c.vehicle_id.toLowerCase().includes(filter));
  $("customer-count").textContent = filter
    ? `${list.length} of ${state.customers.length}` : `${state.customers.length}`;
  const body = $("customers").tBodies[0];
  body.replaceChildren(...list.slice(0, MAX_CUSTOMER_ROWS).map((c) => el("tr", {
    dataset: { vehicle: c.vehicle_id }, class: c.vehicle_id === state.selected ? "selected" : "" },
  el("td", {}, el("button", { type: "button", class: "link",
    onclick: () => showCustomer(c.vehicle_id) }, c.vehicle_id)),
  el("td", { class: "num" }, c.logs), el("td", { class: "num" }, hours(c.duration_s)),
  el("td", { class: "num" }, km(c.distance_m)), el("td", {}, when(c.last_start_time)))));
  if (list.length > MAX_CUSTOMER_ROWS) {
    body.append(el("tr", { class: "gap" }, el("td", { colspan: 5 },
      `… ${list.length - MAX_CUSTOMER_ROWS} more: filter by vehicle_id`)));
  }
  if (!state.customers.length) {
    body.append(el("tr", {}, el("td", { colspan: 5, class: "hint" },
      "No customers yet: vehicles appear once they post a classified log.")));
  }
}

function markSelected() {
  for (const tr of document.querySelectorAll("tr[data-vehicle]")) {
    tr.classList.toggle("selected", tr.dataset.vehicle === state.selected);
  }
}

async function showCustomer(vehicleId) {
  const seq = ++state.seq.customer;
  state.selected = vehicleId;
  markSelected();
  let c;
  try {
    c = await getJson(`customers/${seg(vehicleId)}`);
  } catch (err) {
    if (seq === state.seq.customer) fail(err);
    return;
  }
  if (seq !== state.seq.customer) return;
  $("customer-title").textContent = `Customer ${c.vehicle_id}`;
  $("customer-hint").hidden = true;
  $("customer-detail").hidden = false;
  $("download").disabled = false;
  $("download").dataset.vehicle = c.vehicle_id;
  $("replay-command").value = `motoprofile replay track --fleet ${SERVICE_URL} --customer ` +
    `${shQuote(c.vehicle_id)} -o ${shQuote(`track-${safeName(c.vehicle_id)}`)}`;
  const v = c.histograms.vertical;
  const l = c.histograms.lateral;
  $("customer-detail").dataset.vehicle = c.vehicle_id;
  $("customer-totals").replaceChildren(
    ...term("logs", c.logs), ...term("records", c.records),
    ...term("hours", hours(c.duration_s)), ...term("km", km(c.distance_m)),
    ...term("first log", when(c.first_start_time)), ...term("last log", when(c.last_start_time)),
    ...term("above 60 m/s", `${v.above_top_speed_s} s`),
    el("dt", {}, "scores"), el("dd", { id: "customer-scores", class: "scores" }));
  renderCustomerScores();
  drawCustomerMap("vertical", v);
  drawCustomerMap("lateral", l);
  const lon = c.histograms.longitudinal;
  if (lon) {
    drawCustomerMap("longitudinal", lon, c.unmeasured_longitudinal_s
      ? `${c.unmeasured_longitudinal_s} s of older logs without longitudinal data` : "");
  } else {
    $("map-longitudinal").replaceChildren(el("h3", {}, "Longitudinal"),
      el("p", { class: "hint" }, "No longitudinal histogram."));
  }
}

function term(name, value) {
  return [el("dt", {}, name), el("dd", {}, value)];
}

function renderCustomerScores() {
  const dd = $("customer-scores");
  if (!dd) return;
  const parts = [];
  for (const r of state.rankings) {
    const c = r.customers.find((x) => x.vehicle_id === state.selected);
    if (!c) continue;
    const design = r.design_relevant && r.design_relevant.vehicle_id === c.vehicle_id;
    parts.push(el("span", { class: design ? "score design" : "score" },
      `${r.load}: rank ${c.rank}/${r.customer_count}, ${formatValue(c.damage_score)}`));
  }
  dd.replaceChildren(...(parts.length ? parts : ["–"]));
}

function drawCustomerMap(kind, hist, extraNote = "") {
  // hatch the cells that the first ticked matrix of this kind leaves without a score
  const m = state.matrices.find((x) => x.matrix.kind === kind && state.loads.has(x.load));
  const mask = m ? m.matrix.values.map((row) => row.map((d) => d === null)) : null;
  const box = $(`map-${kind}`);
  const title = { vertical: "Seconds per road class × speed",
    lateral: "Seconds per curvature × speed",
    longitudinal: "Seconds per longitudinal acceleration × speed" }[kind];
  const note = kind === "lateral" && hist.invalid_cell_s
    ? el("p", { class: "hint" }, `${hist.invalid_cell_s} s outside the curvature rows`)
    : extraNote ? el("p", { class: "hint" }, extraNote) : "";
  box.replaceChildren(el("h3", {}, title), heatmap({
    ...axes(kind, hist.rows, hist.speed_bins_mps), values: hist.counts, unit: "s", kind,
    mask, maskNote: m ? m.load : "" }), note);
}

async function downloadProfile() {
  const id = $("download").dataset.vehicle;
  if (!id) return;
  const button = $("download");
  button.disabled = true;
  button.textContent = "Downloading…";
  try {
    const blob = await getBlob(`customers/${seg(id)}/profile`);
    const url = URL.createObjectURL(new Blob([blob], { type: "application/json" }));
    const a = el("a", { href: url, download: `${safeName(id)}-profile.json` });
    document.body.append(a);
    a.click();
    a.remove();
    setTimeout(() => URL.revokeObjectURL(url), 10000);
  } catch (err) {
    fail(err);
  } finally {
    button.disabled = false;
    button.textContent = "Download profile";
  }
}

async function copyCommand() {
  const input = $("replay-command");
  const button = $("copy-command");
  try {
    await navigator.clipboard.writeText(input.value);
    button.textContent = "Copied";
  } catch {
    input.select(); // no clipboard API (plain http off localhost): leave it selected
    button.textContent = "Press Ctrl+C";
  }
  setTimeout(() => { button.textContent = "Copy"; }, 2000);
}

// ---- wiring --------------------------------------------------------------------

function debounce(fn, ms) {
  let timer = null;
  return () => { clearTimeout(timer); timer = setTimeout(fn, ms); };
}

function init() {
  $("token-form").addEventListener("submit", (e) => {
    e.preventDefault();
    const token = $("token").value.trim();
    if (!token) return;
    setToken(token);
    $("token").value = "";
    connect();
  });
  $("forget").addEventListener("click", () => {
    clearToken();
    window.location.reload();
  });
  $("ranking-form").addEventListener("submit", (e) => e.preventDefault());
  const requery = () => { if (getToken()) loadRanking().catch(fail); };
  $("percentile").addEventListener("input", debounce(requery, 300));
  $("percentile").addEventListener("change", requery);
  $("per-km").addEventListener("change", requery);
  $("statistic").addEventListener("change", () => {
    if (getToken()) loadMatrices().then(loadRanking).catch(fail);
  });
  $("customer-filter").addEventListener("input", renderCustomers);
  $("download").addEventListener("click", downloadProfile);
  $("copy-command").addEventListener("click", copyCommand);
  if (getToken()) connect();
}

init();
