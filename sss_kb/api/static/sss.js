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
  // one canvas for the thousands of cells; ?renderer=svg draws them as SVG paths (bench/page.py's baseline)
  const svg = new URLSearchParams(location.search).get("renderer") === "svg";
  const canvas = sss.canvas || (sss.canvas = svg ? L.svg() : L.canvas({padding: 0.2}));
  const levels = [...new Set(doc.features.map(f => f.properties.z_min))].sort((a, b) => a - b);
  const slider = document.getElementById("height");
  const keep = sss.cellLevels ? sss.cellLevels[+slider.value] : undefined;
  slider.max = Math.max(0, levels.length - 1);
  slider.value = levels.includes(keep) ? levels.indexOf(keep) : Math.min(1, levels.length - 1);
  sss.cellLevels = levels;
  const layer = L.layerGroup().addTo(map);
  sss.showCells = () => {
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
  sss.showCells();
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
    const props = (sss.objects.find(f => f.properties.iri === iri) || {properties: {}}).properties;
    box.replaceChildren(
      el("h2", {"data-iri": iri}, short(iri)),
      props.kind === "building" ? stateForm(iri, props) : "",
      el("h3", {}, "facts"), table(["property", "value", "graph"], d.facts.map(f => [short(f.predicate), short(f.object), short(f.graph)])),
      el("h3", {}, "RCC8 relations"), table(["relation", "to"], d.relations.map(r => [r.relation, short(r.object)])),
      el("h3", {}, "seen by"), table(["scan", "time", "robot"], d.observations.map(o => [short(o.scan), o.time, short(o.robot)])),
      el("h3", {}, "inferred by the rules"), table(["fact", "value", "rule"], d.inferred.map(i => [short(i.predicate), short(i.object), short(i.rule)])));
  } catch (e) {
    box.replaceChildren(el("p", {class: "error"}, e.message));
  }
}

function stateForm(iri, p) {
  // what a team states about the building: written with the token, then the rules run again
  const form = el("form", {id: "state-form", "aria-label": "what the team states"});
  const checked = el("input", {type: "checkbox", id: "state-checked"});
  checked.checked = !!p.checked;
  const use = el("select", {id: "state-use"}, el("option", {value: ""}, "(use unchanged)"));
  for (const u of sss.uses) use.append(el("option", {value: u.use}, u.label || u.use));
  const victims = el("input", {type: "number", id: "state-victims", min: "0", max: "10000", placeholder: "unchanged"});
  const message = el("p", {id: "state-message", role: "status", "aria-live": "polite"});
  form.append(
    el("p", {}, `damage ${local(p.damage || p.estimated_damage) || "not estimated"}, victim probability `,
       el("strong", {id: "state-probability"}, local(p.victim_probability) || "not inferred")),
    el("label", {}, checked, " checked by a team"), " ",
    el("label", {}, "use ", use), " ",
    el("label", {}, "live victims found ", victims), " ",
    el("button", {type: "submit"}, "Save"), message);
  form.addEventListener("submit", async e => {
    e.preventDefault();
    const body = {checked: checked.checked};
    if (use.value) body.use = use.value;
    if (victims.value !== "") body.live_victims = +victims.value;
    message.textContent = "saving…";
    try {
      const id = iri.startsWith(DATA) ? iri.slice(DATA.length) : iri;
      const done = await (await api("/objects/" + id, {method: "PATCH", body: JSON.stringify(body),
                                                      headers: {"Content-Type": "application/json"}})).json();
      message.textContent = `saved; the rules ran: victim probability ${local(done.victim_probability) || "none"}`;
      await refresh();
    } catch (err) {
      message.replaceChildren(el("span", {class: "error"}, "refused: " + err.message));
    }
  });
  return form;
}

async function refresh() {
  const [objects, cells, robots] = await Promise.all(
    ["/objects.geojson", "/cells.geojson", "/robots"].map(p => api(p).then(r => r.json())));
  for (const name of ["objects", "cells", "robots"]) if (sss.layers[name]) sss.map.removeLayer(sss.layers[name]);
  draw(objects, cells, robots);
  sss.refreshes = (sss.refreshes || 0) + 1;
}

function draw(objects, cells, robots) {
  drawObjects(sss.map, objects);
  drawCells(sss.map, cells);
  drawRobots(sss.map, robots, "sss:crs" in objects);
  sss.objects = objects.features;
  sss.cells = cells.features;
  sss.robots = robots;
  const buildings = objects.features.filter(f => f.properties.kind === "building");
  sss.buildings = buildings.length;
  const list = document.getElementById("object-list");
  list.replaceChildren(el("option", {value: ""}, "—"));
  for (const f of objects.features) list.append(el("option", {value: f.properties.iri}, `${f.properties.subclass || f.properties.kind} ${f.properties.id}`));
  const others = objects.features.filter(f => !["building", "ground"].includes(f.properties.kind)).length;
  setStatus(`${buildings.length} buildings, ${others} other objects, ` +
            `${cells.features.length} space cells, ${robots.length} robots` +
            (sss.generation != null ? ` · updated ${new Date().toLocaleTimeString()}` : ""));
}

async function listen() {
  // Server-Sent Events read with fetch, which can send the token (EventSource cannot)
  for (;;) {
    try {
      const r = await api("/events", {headers: {Accept: "text/event-stream"}});
      const reader = r.body.getReader();
      const decoder = new TextDecoder();
      let buffer = "";
      for (;;) {
        const {value, done} = await reader.read();
        if (done) break;
        buffer += decoder.decode(value, {stream: true});
        let end;
        while ((end = buffer.indexOf("\n\n")) >= 0) {
          const message = buffer.slice(0, end);
          buffer = buffer.slice(end + 2);
          const data = message.split("\n").filter(l => l.startsWith("data: ")).map(l => l.slice(6)).join("");
          if (!data) continue;
          const generation = JSON.parse(data).generation;
          const first = sss.generation == null;
          sss.generation = generation;
          if (!first) await refresh();
        }
      }
    } catch (e) { /* the server went away: try again shortly */ }
    await new Promise(done => setTimeout(done, 2000));
  }
}

function pickEnds() {
  // the next two clicks on the map are the start and the goal
  selectTab("plan");
  const status = document.getElementById("plan-status");
  status.textContent = "click the start on the map";
  sss.map.getContainer().style.cursor = "crosshair";
  const ends = [];
  const take = e => {
    const xy = [e.latlng.lng, e.latlng.lat];
    ends.push(xy);
    document.getElementById(ends.length === 1 ? "plan-from" : "plan-to").value =
      xy.map(v => v.toFixed(sss.local ? 2 : 7)).join(", ");
    if (ends.length === 1) { status.textContent = "now click the goal"; sss.map.once("click", take); return; }
    sss.map.getContainer().style.cursor = "";
    plan();
  };
  sss.map.once("click", take);
}

async function plan() {
  const status = document.getElementById("plan-status");
  const parse = id => document.getElementById(id).value.split(",").map(Number);
  const from = parse("plan-from"), to = parse("plan-to");
  if (from.length !== 2 || to.length !== 2 || [...from, ...to].some(v => !Number.isFinite(v))) {
    status.replaceChildren(el("span", {class: "error"}, "give the start and the goal as two numbers each"));
    return;
  }
  const body = {from, to, method: document.getElementById("plan-method").value, lonlat: !sss.local};
  const robot = document.getElementById("plan-robot").value;
  if (robot) body.robot = robot;
  status.textContent = "planning…";
  if (sss.layers.path) sss.map.removeLayer(sss.layers.path);
  try {
    const f = await (await api("/plan", {method: "POST", body: JSON.stringify(body), headers: {"Content-Type": "application/json"}})).json();
    sss.lastPlan = f;
    const layer = L.layerGroup().addTo(sss.map);
    L.circleMarker([from[1], from[0]], {radius: 6, color: "#000", fillColor: "#009E73", fillOpacity: 1}).addTo(layer);
    L.circleMarker([to[1], to[0]], {radius: 6, color: "#000", fillColor: "#D55E00", fillOpacity: 1}).addTo(layer);
    sss.layers.path = layer;
    if (!f.properties.found) {
      status.replaceChildren(el("span", {class: "error", id: "plan-reason"}, "no path: " + f.properties.reason));
      return;
    }
    L.polyline(f.geometry.coordinates.map(([x, y]) => [y, x]), {color: "#0072B2", weight: 4}).addTo(layer);
    const p = f.properties;
    status.textContent = `${p.method} path: ${p.length_m.toFixed(1)} m (cost ${p.cost_m.toFixed(1)} m, climb ${p.climb_m.toFixed(1)} m), ${p.cells} cells`;
  } catch (e) {
    status.replaceChildren(el("span", {class: "error"}, e.message));
  }
}

function selectTab(name) {
  for (const t of ["object", "query", "plan"]) {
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
  document.getElementById("token").addEventListener("change", e => {
    sessionStorage.setItem("sss-token", e.target.value);
    if (!sss.ready) location.reload();   // a server with a read token: load the site with it now
  });
  document.getElementById("tab-object").addEventListener("click", () => selectTab("object"));
  document.getElementById("tab-query").addEventListener("click", () => selectTab("query"));
  document.getElementById("tab-plan").addEventListener("click", () => selectTab("plan"));
  document.getElementById("plan-pick").addEventListener("click", pickEnds);
  document.getElementById("plan-run").addEventListener("click", plan);
  document.getElementById("run").addEventListener("click", query);
  document.getElementById("csv").addEventListener("click", downloadCsv);
  document.getElementById("height").addEventListener("input", () => sss.showCells && sss.showCells());
  legend();
  const [objects, cells, robots, presets, uses] = await Promise.all(
    ["/objects.geojson", "/cells.geojson", "/robots", "/queries", "/building-uses"].map(p => api(p).then(r => r.json())));
  sss.uses = uses;
  for (const r of robots.filter(r => r.max_slope != null))
    document.getElementById("plan-robot").append(el("option", {value: r.iri}, `${r.type} ${short(r.iri)} (${r.max_slope}°)`));
  const isLocal = sss.local = "sss:crs" in objects;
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
  draw(objects, cells, robots);
  const bounds = sss.layers.objects.getBounds();
  if (bounds.isValid()) map.fitBounds(bounds, {padding: [20, 20]}); else map.setView([0, 0], 0);
  if (window.innerWidth < 1000) document.getElementById("legend-box").open = false;
  document.getElementById("object-list").addEventListener("change", e => e.target.value && showObject(e.target.value));
  const select = document.getElementById("presets");
  presets.forEach((p, k) => select.append(el("option", {value: String(k)}, p.title)));
  const pick = () => { document.getElementById("sparql").value = presets[+select.value].query; };
  select.addEventListener("change", pick);
  if (presets.length) pick();
  sss.ready = true;
  listen();
}

// the pixel of a site point (x, y in the map's frame), for tests that click as a user would
sss.pixelAt = (x, y) => {
  const p = sss.map.latLngToContainerPoint(L.latLng(y, x));
  const box = document.getElementById("map").getBoundingClientRect();
  return {x: box.left + p.x, y: box.top + p.y};
};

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
