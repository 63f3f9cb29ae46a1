// The command post's page: the site from the SSS API on a Leaflet map, an object's facts, the SPARQL console.
"use strict";

const DATA = "https://w3id.org/sss/data/";
// ColorBrewer YlOrRd for damage (readable with every common colour vision deficiency) and Okabe and Ito's
// palette for the space cells: the two never share a hue's meaning
const DAMAGE = {NoDamage: ["#ffffb2", "no damage"], LightDamage: ["#fecc5c", "light"], MediumDamage: ["#fd8d3c", "medium"],
                HeavyDamage: ["#f03b20", "heavy"], Collapsed: ["#bd0026", "collapsed"], null: ["#d9d9d9", "not estimated"]};
const VICTIMS = {HighVictimProbability: [4, "high"], MediumVictimProbability: [2.5, "medium"],
                 LowVictimProbability: [1.2, "low"], NoVictims: [0.6, "none"]};
const STATUS = {Free: ["#009E73", "free"], AttentionNeeded: ["#E69F00", "attention needed"],
                Dangerous: ["#D55E00", "dangerous"], Unknown: ["#999999", "unknown"]};
const KIND = {vegetation: "#56B4E9", other: "#CC79A7"};

const sss = window.sss = {ready: false, objects: [], cells: [], robots: [], layers: {}, errors: []};

function local(v) { return v == null ? null : String(v).split("#").pop(); }
function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  for (const c of children) e.append(c instanceof Node ? c : document.createTextNode(c == null ? "" : String(c)));
  return e;
}
function short(iri) {
  if (iri == null) return "";
  for (const [base, p] of [[DATA, "data:"], ["https://w3id.org/sss/ontology#", "sss:"], ["https://w3id.org/sss/graph/", "graph:"],
                           ["http://www.w3.org/1999/02/22-rdf-syntax-ns#", "rdf:"], ["http://www.w3.org/2002/07/owl#", "owl:"],
                           ["http://www.opengis.net/ont/geosparql#", "geo:"], ["http://www.w3.org/2000/01/rdf-schema#", "rdfs:"],
                           ["http://www.w3.org/ns/sosa/", "sosa:"], ["http://www.w3.org/ns/prov#", "prov:"]])
    if (String(iri).startsWith(base)) return p + String(iri).slice(base.length);
  return String(iri);
}

async function api(path, options = {}) {
  const headers = Object.assign({}, options.headers || {});
  const token = document.getElementById("token").value;
  if (token) headers.Authorization = "Bearer " + token;
  const r = await fetch(path, Object.assign({}, options, {headers}));
  if (!r.ok) {
    let message = r.status + " " + r.statusText;
    try { message = (await r.json()).error || message; } catch (e) { /* not JSON */ }
    throw new Error(message);
  }
  return r;
}

function setStatus(text) { document.getElementById("status").textContent = text; }

function buildingStyle(p) {
  const [fill] = DAMAGE[local(p.damage || p.estimated_damage)] || DAMAGE.null;
  const [weight] = VICTIMS[local(p.victim_probability)] || [1];
  return {color: p.checked ? "#0072B2" : "#222", weight, fillColor: fill, fillOpacity: 0.85,
          dashArray: p.checked ? "6 3" : null};
}

function drawObjects(map, doc) {
  const layer = L.geoJSON(doc, {
    filter: f => f.properties.kind !== "ground",
    style: f => f.properties.kind === "building" ? buildingStyle(f.properties)
      : {color: KIND[f.properties.kind] || "#777", weight: 1, fillOpacity: 0.35},
    onEachFeature: (f, l) => {
      l.feature = f;
      l.bindTooltip(`${f.properties.subclass || f.properties.kind} ${f.properties.id || ""}`);
      l.on("click", () => showObject(f.properties.iri));
    },
  }).addTo(map);
  sss.layers.objects = layer;
  return layer;
}

function drawCells(map, doc) {
  const canvas = L.canvas({padding: 0.2});
  const levels = [...new Set(doc.features.map(f => f.properties.z_min))].sort((a, b) => a - b);
  const slider = document.getElementById("height");
  slider.max = Math.max(0, levels.length - 1);
  slider.value = Math.min(1, levels.length - 1);
  const layer = L.layerGroup().addTo(map);
  const show = () => {
    layer.clearLayers();
    const z = levels[+slider.value];
    const here = doc.features.filter(f => f.properties.z_min === z);
    L.geoJSON({type: "FeatureCollection", features: here}, {
      renderer: canvas, interactive: false,
      style: f => ({color: "#555", weight: 0.3, fillColor: (STATUS[f.properties.status] || STATUS.Unknown)[0],
                    fillOpacity: f.properties.status === "Free" ? 0.08 : 0.35}),
    }).addTo(layer);
    document.getElementById("height-value").textContent = z == null ? "no cells"
      : `${z.toFixed(0)} to ${(here[0] ? here[0].properties.z_max : z).toFixed(0)} m (${here.length} cells)`;
    sss.cellsShown = here.length;
  };
  slider.addEventListener("input", show);
  show();
  sss.layers.cells = layer;
}

function drawRobots(map, robots, local) {
  const layer = L.layerGroup().addTo(map);
  for (const r of robots) {
    if (!r.position) continue;
    const at = local ? L.latLng(r.position[1], r.position[0]) : null;
    if (!at) continue;
    L.circleMarker(at, {radius: 7, color: "#000", weight: 2, fillColor: "#0072B2", fillOpacity: 1})
      .bindTooltip(`${r.type} ${short(r.iri)} (last scan position)`).addTo(layer);
  }
  sss.layers.robots = layer;
}

function legend() {
  const box = document.getElementById("legend");
  box.replaceChildren();
  const row = (colour, text, border) => el("div", {}, Object.assign(el("i"), {style: `background:${colour};${border || ""}`}), text);
  box.append(el("h3", {}, "building damage (fill)"));
  for (const [c, t] of Object.values(DAMAGE)) box.append(row(c, t));
  box.append(el("h3", {}, "victim probability (outline)"));
  for (const [w, t] of Object.values(VICTIMS)) box.append(row("#fff", t, `border-width:${Math.max(1, w)}px`));
  box.append(row("#fff", "checked by a team", "border:2px dashed #0072B2"));
  box.append(el("h3", {}, "space cells"));
  for (const [c, t] of Object.values(STATUS)) box.append(row(c, t));
  box.append(el("h3", {}, "objects"));
  box.append(row(KIND.vegetation, "vegetation"), row(KIND.other, "other"), row("#0072B2", "robot", "border-radius:50%"));
}

async function showObject(iri) {
  selectTab("object");
  const box = document.getElementById("object-detail");
  box.replaceChildren(el("p", {}, "loading…"));
  try {
    const id = iri.startsWith(DATA) ? iri.slice(DATA.length) : iri;
    const d = await (await api("/objects/" + id.split("/").map(encodeURIComponent).join("/"))).json();
    const table = (head, rows) => {
      const t = el("table", {}, el("tr", {}, ...head.map(h => el("th", {}, h))));
      for (const r of rows) t.append(el("tr", {}, ...r.map(c => el("td", {}, c))));
      return t;
    };
    box.replaceChildren(
      el("h2", {"data-iri": iri}, short(iri)),
      el("h3", {}, "facts"), table(["property", "value", "graph"], d.facts.map(f => [short(f.predicate), short(f.object), short(f.graph)])),
      el("h3", {}, "RCC8 relations"), table(["relation", "to"], d.relations.map(r => [r.relation, short(r.object)])),
      el("h3", {}, "seen by"), table(["scan", "time", "robot"], d.observations.map(o => [short(o.scan), o.time, short(o.robot)])),
      el("h3", {}, "inferred by the rules"), table(["fact", "value", "rule"], d.inferred.map(i => [short(i.predicate), short(i.object), short(i.rule)])));
  } catch (e) {
    box.replaceChildren(el("p", {class: "error"}, e.message));
  }
}

function selectTab(name) {
  for (const t of ["object", "query"]) {
    document.getElementById("tab-" + t).setAttribute("aria-selected", String(t === name));
    document.getElementById(t).hidden = t !== name;
  }
}

async function runQuery(accept) {
  const text = document.getElementById("sparql").value;
  return api("/sparql", {method: "POST", body: text, headers: {"Content-Type": "application/sparql-query", Accept: accept}});
}

async function query() {
  const status = document.getElementById("query-status");
  const out = document.getElementById("results");
  status.textContent = "running…";
  out.replaceChildren();
  try {
    const started = performance.now();
    const doc = await (await runQuery("application/sparql-results+json")).json();
    const vars = doc.head.vars || [];
    const rows = doc.results ? doc.results.bindings : [];
    const t = el("table", {id: "result-table"}, el("tr", {}, ...vars.map(v => el("th", {}, v))));
    for (const b of rows) t.append(el("tr", {}, ...vars.map(v => el("td", {}, b[v] ? short(b[v].value) : ""))));
    out.append(doc.boolean !== undefined ? el("p", {}, String(doc.boolean)) : t);
    status.textContent = `${rows.length} rows in ${Math.round(performance.now() - started)} ms`;
  } catch (e) {
    status.replaceChildren(el("span", {class: "error"}, e.message));
  }
}

async function downloadCsv() {
  try {
    const blob = await (await runQuery("text/csv")).blob();
    const a = el("a", {href: URL.createObjectURL(blob), download: "sss-query.csv"});
    document.body.append(a);
    a.click();
    a.remove();
  } catch (e) {
    document.getElementById("query-status").replaceChildren(el("span", {class: "error"}, e.message));
  }
}

async function main() {
  document.getElementById("token").value = sessionStorage.getItem("sss-token") || "";
  document.getElementById("token").addEventListener("change", e => sessionStorage.setItem("sss-token", e.target.value));
  document.getElementById("tab-object").addEventListener("click", () => selectTab("object"));
  document.getElementById("tab-query").addEventListener("click", () => selectTab("query"));
  document.getElementById("run").addEventListener("click", query);
  document.getElementById("csv").addEventListener("click", downloadCsv);
  legend();
  const [objects, cells, robots, presets] = await Promise.all(
    ["/objects.geojson", "/cells.geojson", "/robots", "/queries"].map(p => api(p).then(r => r.json())));
  const isLocal = "sss:crs" in objects;
  const map = L.map("map", isLocal ? {crs: L.CRS.Simple, minZoom: -8, maxZoom: 6, zoomSnap: 0.25} : {zoomSnap: 0.25});
  sss.map = map;
  const controls = L.control({position: "bottomleft"});
  controls.onAdd = () => {
    const box = document.getElementById("layers");
    L.DomEvent.disableClickPropagation(box);
    L.DomEvent.disableScrollPropagation(box);
    return box;
  };
  controls.addTo(map);
  const drawn = drawObjects(map, objects);
  drawCells(map, cells);
  drawRobots(map, robots, isLocal);
  const bounds = drawn.getBounds();
  if (bounds.isValid()) map.fitBounds(bounds, {padding: [20, 20]}); else map.setView([0, 0], 0);
  if (window.innerWidth < 1000) document.getElementById("legend-box").open = false;
  sss.objects = objects.features;
  sss.cells = cells.features;
  sss.robots = robots;
  const buildings = objects.features.filter(f => f.properties.kind === "building");
  sss.buildings = buildings.length;
  const list = document.getElementById("object-list");
  list.append(el("option", {value: ""}, "—"));
  for (const f of objects.features) list.append(el("option", {value: f.properties.iri}, `${f.properties.subclass || f.properties.kind} ${f.properties.id}`));
  list.addEventListener("change", e => e.target.value && showObject(e.target.value));
  const select = document.getElementById("presets");
  presets.forEach((p, k) => select.append(el("option", {value: String(k)}, p.title)));
  const pick = () => { document.getElementById("sparql").value = presets[+select.value].query; };
  select.addEventListener("change", pick);
  if (presets.length) pick();
  setStatus(`${buildings.length} buildings, ${objects.features.length - buildings.length} other objects, ` +
            `${cells.features.length} space cells, ${robots.length} robots`);
  sss.ready = true;
}

// the pixel of an object's middle, for tests that click it as a user would
sss.pixelOf = iri => {
  let found = null;
  sss.layers.objects.eachLayer(l => { if (l.feature.properties.iri === iri) found = l; });
  if (!found) return null;
  const p = sss.map.latLngToContainerPoint(found.getBounds().getCenter());
  const box = document.getElementById("map").getBoundingClientRect();
  return {x: box.left + p.x, y: box.top + p.y};
};

main().catch(e => { sss.errors.push(String(e)); setStatus("the site could not be loaded: " + e.message); console.error(e); });
