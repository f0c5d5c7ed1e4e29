// drilltwin RTOC dashboard. The API is SI; this page converts to driller units for display.
// Data arrive over the websocket /ws (hello with history, then batches of updates); no polling.
// Reads need a log-in unless the server allows anonymous viewing: every request sends the
// session's bearer token (a fetch's Authorization header, the websocket's hello).
"use strict";

(() => {
  const G0 = 9.80665;                       // standard gravity [m/s²]: t (tonne-force) = 1000·g0 N
  const RPM_PER_RAD_S = 60 / (2 * Math.PI);
  const DEPTH_METRES = 200;                 // depth log span requested at hello [m]
  const MAX_ROWS = 40000;                   // most time rows kept in the page
  const FORCE_UNITS = {t: {factor: 1 / (1000 * G0), unit: "t"}, kN: {factor: 1e-3, unit: "kN"}};
  const REGIME_COLOURS = ["#2e9d4f", "#e0c326", "#ef7d22", "#d6453d"];
  const MAX_LIST = 200;                     // advisories and audit events kept in the page

  const ui = {
    forceUnit: localStorage.getItem("drilltwin.forceUnit") || "t",
    scales: storedScales(),   // track → "fixed" | "auto": the driller's choice per track (default: fixed)
    windowS: 600,
    well: new URLSearchParams(location.search).get("well"),
  };
  const session = {token: sessionStorage.getItem("drilltwin.token"), user: sessionStorage.getItem("drilltwin.user")};
  const data = {
    tracks: {},            // track name → the registry's entry (GET /api/tracks): unit (SI), display_unit, ...
    time: newSeries(),     // time-based rows of ui.well
    depth: newSeries(),    // depth-based rows of ui.well
    latest: {},            // track name → {value, time_s}
    setpoint: null, controller: null, advisories: [], audit: [], stabilityMap: null,
    wells: new Set(),
  };
  const link = {ws: null, retry: 0, timer: null, lastReceipt: null, waitingForLogin: false};
  const RENDER_MS = {time: 500, depth: 1000, map: 1000};
  const dirty = {time: false, depth: false};
  let lastDepthRender = 0, lastMapRender = 0;

  // --- units -----------------------------------------------------------------------------------
  // The registry's display unit of a track (display value = SI × factor); a force [N] in the
  // unit chosen on the page (t or kN).
  function display(track) {
    const t = data.tracks[track];
    if (!t) return {factor: 1, unit: ""};
    return t.unit === "N" ? FORCE_UNITS[ui.forceUnit] : {factor: t.display_factor, unit: t.display_unit};
  }
  // The track registry (GET /api/tracks), read once before the websocket opens: false when it
  // needs a log-in (GET /api/session, never refused, says so without a failing read).
  async function loadTracks() {
    const headers = session.token ? {Authorization: `Bearer ${session.token}`} : {};
    const access = await fetch("/api/session", {headers});
    if (!access.ok) throw new Error(`GET /api/session: HTTP ${access.status}`);
    const {user, anonymous_read: anonymous} = await access.json();
    if (user === null && !anonymous) return false;
    const response = await fetch("/api/tracks", {headers});
    if (response.status === 401) return false;
    if (!response.ok) throw new Error(`GET /api/tracks: HTTP ${response.status}`);
    data.tracks = (await response.json()).tracks;
    renderScaleControls();
    return true;
  }
  const scaled = (track, values) => { const f = display(track).factor; return values.map(v => (v === null ? null : v * f)); };
  function fmt(track, value) {
    if (value === null || value === undefined) return "–";
    const v = value * display(track).factor;
    const digits = Math.abs(v) >= 100 ? 0 : Math.abs(v) >= 10 ? 1 : 2;
    return v.toFixed(digits);
  }

  // --- series: columns with a shared index, null where a track was absent ------------------------
  function newSeries() { return {index: [], cols: {}, seq: 0}; }
  // Rows from `start` on; the time series skips frames it holds already (seq <= series.seq: the
  // hello's history overlaps the first pushes), the depth series rows not below its last depth.
  function appendRows(series, index, values, start) {
    if (start === index.length) return;
    const n0 = series.index.length, added = index.length - start;
    for (let i = start; i < index.length; i++) series.index.push(index[i]);
    for (const name of new Set([...Object.keys(series.cols), ...Object.keys(values)])) {
      const col = series.cols[name] || (series.cols[name] = new Array(n0).fill(null));
      const incoming = values[name];
      for (let i = start; i < index.length; i++) col.push(incoming ? incoming[i] : null);
      if (col.length !== n0 + added) throw new Error(`series column ${name} out of step`);
    }
  }
  function trimRows(series, minIndex, maxRows) {
    let cut = 0;
    while (cut < series.index.length && series.index[cut] < minIndex) cut++;
    cut = Math.max(cut, series.index.length - maxRows);
    if (cut <= 0) return;
    series.index.splice(0, cut);
    for (const col of Object.values(series.cols)) col.splice(0, cut);
  }
  function fromHistory(history, indexName) {
    const series = newSeries();
    if (history) { appendRows(series, history[indexName], history.values, 0); series.seq = history.seq; }
    return series;
  }

  // --- tracks (mud-log style: value across, time or depth down) ----------------------------------
  // The logs' panels; a panel's scale is its unitOf track's.
  const P = {
    wob: {title: "WOB", unitOf: "wob", traces: [["wob", "WOB", "#4fc3f7"], ["wob_setpoint", "set point", "#ffffff", "dash"]]},
    speed: {title: "Rotary speed", unitOf: "rotary_speed", traces: [["rotary_speed", "surface", "#81c784"],
      ["rotary_speed_setpoint", "set point", "#ffffff", "dash"], ["bit_speed", "bit", "#ffb74d"]]},
    torque: {title: "Torque", unitOf: "surface_torque", traces: [["surface_torque", "torque", "#ba68c8"]]},
    rop: {title: "ROP", unitOf: "rop", traces: [["rop", "ROP", "#fff176"]]},
    spp: {title: "SPP", unitOf: "standpipe_pressure", traces: [["standpipe_pressure", "SPP", "#4db6ac"]]},
    flow: {title: "Flow in/out", unitOf: "flow_in", traces: [["flow_in", "flow in", "#4fc3f7"],
      ["flow_out", "flow out", "#ff8a65", "dash"]]},
    pits: {title: "Pit gain", unitOf: "pit_gain", traces: [["pit_gain", "pit gain", "#aed581"]]},
    hook: {title: "Hook load", unitOf: "hook_load", traces: [["hook_load", "hook load", "#90a4ae"]]},
    energy: {title: "MSE, ε", unitOf: "mse", traces: [["epsilon_low", "ε low", "rgba(239,125,34,0.5)", "band"],
      ["epsilon_high", "ε band", "rgba(239,125,34,0.5)", "band"], ["mse", "MSE", "#e57373"],
      ["hmse", "HMSE", "#f06292", "dot"], ["epsilon", "ε", "#ef7d22"]]},
    msi: {title: "MSI", unitOf: "msi", traces: [["msi", "MSI", "#a1887f"]]},
    window: {title: "Pressure window", unitOf: "ecd", traces: [["pore_density", "pore", "#64b5f6"],
      ["fracture_density", "fracture", "#e57373"], ["ecd", "ECD", "#ffffff"], ["trip_density", "trip", "#ffb74d", "dot"]]},
    kick: {title: "Kick vote", unitOf: "kick_score", traces: [["kick_score", "kick vote", "#ff8a65"]]},
  };
  const TIME_TRACKS = [P.wob, P.speed, P.torque, P.rop, P.spp, P.flow, P.pits, P.hook, P.energy, P.msi, P.window, P.kick];
  const DEPTH_TRACKS = [P.wob, P.speed, P.rop, P.torque, P.energy, P.window];
  const TRACK_NAMES = [...new Set([...TIME_TRACKS, ...DEPTH_TRACKS].flatMap(t => t.traces.map(tr => tr[0]))
    .concat(["hole_depth", "bit_depth", "pit_volume"]))];

  // --- scales: the registry's default range of a track (SI), fixed unless the driller unfixes it ---
  function storedScales() {
    try { return JSON.parse(localStorage.getItem("drilltwin.scales") || "{}"); } catch { return {}; }
  }
  // The panel's fixed range in display units, or null (autoscale: no default, or unfixed).
  function fixedRange(panel) {
    const t = data.tracks[panel.unitOf];
    if (!t || !t.scale || ui.scales[panel.unitOf] === "auto") return null;
    const f = display(panel.unitOf).factor;
    return [t.scale[0] * f, t.scale[1] * f];
  }
  function toggleScale(track) {
    ui.scales[track] = ui.scales[track] === "auto" ? "fixed" : "auto";
    localStorage.setItem("drilltwin.scales", JSON.stringify(ui.scales));
    renderScaleControls(); markDirty(true);
  }
  // One fix/unfix button per panel, above its column of the log.
  function renderScaleControls() {
    for (const [id, panels] of [["time-scales", TIME_TRACKS], ["depth-scales", DEPTH_TRACKS]]) {
      const box = $(id);
      box.style.gridTemplateColumns = `repeat(${panels.length}, minmax(0, 1fr))`;
      box.replaceChildren(...panels.map(panel => {
        const range = fixedRange(panel), unit = display(panel.unitOf).unit, t = data.tracks[panel.unitOf];
        const button = element("button", {type: "button", class: "scale", "data-track": panel.unitOf, "data-fixed": String(Boolean(range)),
          title: range ? `${panel.title}: fixed ${sig4(range[0])}–${sig4(range[1])} ${unit}; click to autoscale`
            : t && t.scale ? `${panel.title}: autoscale; click to fix the scale` : `${panel.title}: autoscale (no default scale)`},
          range ? "fixed" : "auto");
        button.disabled = !(t && t.scale);
        button.addEventListener("click", () => toggleScale(panel.unitOf));
        return button;
      }));
    }
  }

  function tracePanels(panels, series, indexTransform) {
    const y = series.index.map(indexTransform);
    const traces = [];
    panels.forEach((panel, i) => {
      for (const [track, name, colour, style] of panel.traces) {
        const trace = {type: "scatter", mode: "lines", name, x: scaled(track, series.cols[track] || []), y,
                       xaxis: i ? `x${i + 1}` : "x", yaxis: "y", line: {color: colour, width: 1.4}, connectgaps: false,
                       hovertemplate: `${name} %{x:.4g} ${display(track).unit}<extra></extra>`};
        if (style === "dash" || style === "dot") trace.line.dash = style;
        if (style === "band") {
          trace.line.width = 0.5;
          if (track === "epsilon_high") { trace.fill = "tonextx"; trace.fillcolor = "rgba(239,125,34,0.18)"; }
        }
        traces.push(trace);
      }
    });
    return traces;
  }
  function panelLayout(panels, yaxis) {
    const n = panels.length, gap = 0.012;
    const layout = {
      margin: {l: 64, r: 8, t: 66, b: 8}, showlegend: false, hovermode: "closest",
      paper_bgcolor: "#1a2129", plot_bgcolor: "#11161c", font: {color: "#dce3ea", size: 11},
      yaxis: Object.assign({gridcolor: "#2c3742", zeroline: false}, yaxis),
    };
    panels.forEach((panel, i) => {
      const range = fixedRange(panel);
      layout[i ? `xaxis${i + 1}` : "xaxis"] = {
        domain: [i / n + gap, (i + 1) / n - gap], side: "top", anchor: "y", gridcolor: "#2c3742", zeroline: false, nticks: 3,
        title: {text: `${panel.title.replace(" ", "<br>")}<br>[${display(panel.unitOf).unit}]`, font: {size: 10}}, tickfont: {size: 9},
        ...(range ? {range, autorange: false} : {autorange: true}),
      };
    });
    return layout;
  }
  const PLOT_CONFIG = {displayModeBar: false, responsive: true};

  function renderTimeTracks() {
    const series = data.time;
    const last = series.index.length ? series.index[series.index.length - 1] : Date.now() / 1000;
    const yaxis = {type: "date", range: [last * 1000, (last - ui.windowS) * 1000], title: {text: "rig time (UTC)"}};
    Plotly.react("time-tracks", tracePanels(TIME_TRACKS, series, t => t * 1000), panelLayout(TIME_TRACKS, yaxis), PLOT_CONFIG);
  }
  function renderDepthTracks() {
    const yaxis = {autorange: "reversed", title: {text: "measured depth [m]"}};
    Plotly.react("depth-tracks", tracePanels(DEPTH_TRACKS, data.depth, d => d), panelLayout(DEPTH_TRACKS, yaxis), PLOT_CONFIG);
  }

  function renderStabilityMap() {
    const entry = data.stabilityMap;
    const layout = {margin: {l: 56, r: 8, t: 8, b: 44}, paper_bgcolor: "#1a2129", plot_bgcolor: "#11161c",
                    font: {color: "#dce3ea", size: 11}, showlegend: true, legend: {orientation: "h", y: -0.3},
                    xaxis: {title: {text: "rotary speed [rpm]"}}, yaxis: {title: {text: `WOB [${display("wob").unit}]`}}};
    if (!entry) {
      layout.annotations = [{text: "no stability map published yet", showarrow: false, xref: "paper", yref: "paper", x: 0.5, y: 0.5}];
      Plotly.react("stability-map", [], layout, PLOT_CONFIG);
      return;
    }
    const m = entry.map, n = m.regimes.length;
    const colourscale = REGIME_COLOURS.slice(0, n).flatMap((c, k) => [[k / n, c], [(k + 1) / n, c]]);
    const traces = [{
      type: "heatmap", x: scaled("rotary_speed", m.omega_rad_s), y: scaled("wob", m.wob_n), z: m.regime,
      zmin: -0.5, zmax: n - 0.5, colorscale: colourscale, showscale: true, name: "regime",
      colorbar: {tickvals: m.regimes.map((_, k) => k), ticktext: m.regimes, thickness: 10},
      customdata: m.regime.map(row => row.map(code => m.regimes[code])),
      hovertemplate: "%{x:.0f} rpm, %{y:.3g}: %{customdata}<extra></extra>",
    }];
    if (entry.boundary) {
      traces.push({type: "scatter", mode: "lines", name: "linear boundary", line: {color: "#ffffff", dash: "dash"},
                   x: scaled("rotary_speed", entry.boundary.omega_c_rad_s), y: scaled("wob", entry.boundary.wob_n)});
    }
    const now = data.latest.wob && data.latest.rotary_speed
      ? {wob_n: data.latest.wob.value, omega_rad_s: data.latest.rotary_speed.value} : entry.operating_point;
    traces.push({type: "scatter", mode: "markers", name: "operating point", marker: {symbol: "x", size: 13, color: "#ffffff"},
                 x: [now.omega_rad_s * RPM_PER_RAD_S], y: [now.wob_n * display("wob").factor]});
    if (data.setpoint) {
      traces.push({type: "scatter", mode: "markers", name: "set point", marker: {symbol: "circle-open", size: 12, color: "#4fc3f7"},
                   x: [data.setpoint.omega_rad_s * RPM_PER_RAD_S], y: [data.setpoint.wob_n * display("wob").factor]});
    }
    Plotly.react("stability-map", traces, layout, PLOT_CONFIG);
  }

  // --- text panels -------------------------------------------------------------------------------
  const $ = id => document.getElementById(id);
  function element(tag, attrs, ...children) {
    const el = document.createElement(tag);
    for (const [k, v] of Object.entries(attrs || {})) el.setAttribute(k, v);
    for (const c of children) el.append(c);
    return el;
  }
  const READOUTS = [["hole_depth", "Hole depth"], ["bit_depth", "Bit depth"], ["wob", "WOB"], ["rotary_speed", "RPM"],
    ["bit_speed", "Bit speed"], ["surface_torque", "Torque"], ["rop", "ROP"], ["standpipe_pressure", "SPP"],
    ["flow_in", "Flow in"], ["flow_out", "Flow out"], ["pit_volume", "Pit volume"], ["pit_gain", "Pit gain"],
    ["hook_load", "Hook load"], ["mse", "MSE"], ["msi", "MSI"], ["epsilon", "ε"], ["ecd", "ECD"],
    ["pore_density", "Pore"], ["kick_score", "Kick vote"]];
  function renderReadouts() {
    const box = $("readouts");
    box.replaceChildren(...READOUTS.map(([track, label]) => {
      const latest = data.latest[track];
      let text = fmt(track, latest ? latest.value : null);
      if (track === "epsilon" && latest && data.latest.epsilon_low && data.latest.epsilon_high) {
        text += ` (${fmt(track, data.latest.epsilon_low.value)}–${fmt(track, data.latest.epsilon_high.value)})`;
      }
      return element("div", {class: "readout", id: `ro-${track}`}, element("div", {class: "label"}, label),
        element("span", {class: "value"}, text), element("span", {class: "unit"}, display(track).unit));
    }));
  }
  function renderAutodriller() {
    const c = data.controller;
    const badge = $("ad-engaged");
    const manual = Boolean(c && c.engaged && c.status === "manual");
    badge.dataset.engaged = c ? (manual ? "manual" : String(c.engaged)) : "unknown";
    badge.textContent = c ? (manual ? "MANUAL" : c.engaged ? "ENGAGED" : "DISENGAGED") : "no controller";
    $("ad-mode").textContent = c ? c.mode : "–";
    $("ad-solve").textContent = c && c.solve_time_s !== null ? `${(c.solve_time_s * 1e3).toFixed(1)} ms` : "–";
    $("ad-fallbacks").textContent = c ? String(c.fallbacks) : "–";
    $("ad-status").textContent = c && c.status ? c.status : "–";
    const force = display("wob");
    $("sp-wob-label").textContent = `WOB [${force.unit}]`;
    $("propose-wob-label").textContent = `WOB [${force.unit}]`;
    $("sp-wob").textContent = data.setpoint ? fmt("wob", data.setpoint.wob_n) : "–";
    $("sp-rpm").textContent = data.setpoint ? fmt("rotary_speed", data.setpoint.omega_rad_s) : "–";
    $("act-wob").textContent = fmt("wob", data.latest.wob ? data.latest.wob.value : null);
    $("act-rpm").textContent = fmt("rotary_speed", data.latest.rotary_speed ? data.latest.rotary_speed.value : null);
    if (c !== plotted.controller || ui.forceUnit !== plotted.forceUnit) renderPlan(c);
  }
  // The policy's plan over its horizon: WOB and RPM against the time ahead of the plan's start.
  const plotted = {controller: undefined, forceUnit: null};
  function renderPlan(c) {
    plotted.controller = c; plotted.forceUnit = ui.forceUnit;
    const force = display("wob"), plan = c && c.plan;
    const layout = {margin: {l: 44, r: 44, t: 6, b: 30}, paper_bgcolor: "#1a2129", plot_bgcolor: "#11161c",
                    font: {color: "#dce3ea", size: 10}, showlegend: false,
                    xaxis: {title: {text: "ahead [s]", standoff: 2}, gridcolor: "#2c3742", zeroline: false},
                    yaxis: {title: {text: `WOB [${force.unit}]`}, gridcolor: "#2c3742", zeroline: false, color: "#4fc3f7",
                            tickformat: ".4~g"},
                    yaxis2: {title: {text: "RPM"}, overlaying: "y", side: "right", zeroline: false, color: "#81c784",
                             tickformat: ".4~g"}};
    if (!plan || !plan.t_s.length) {
      layout.annotations = [{text: c ? `no plan: the ${c.mode} policy plans no horizon` : "no controller",
                             showarrow: false, xref: "paper", yref: "paper", x: 0.5, y: 0.5}];
      Plotly.react("ad-plan", [], layout, PLOT_CONFIG);
      return;
    }
    const ahead = plan.t_s.map(t => t - plan.t_s[0]);
    Plotly.react("ad-plan", [
      {type: "scatter", mode: "lines", name: "planned WOB", x: ahead, y: scaled("wob", plan.wob_n), line: {color: "#4fc3f7", shape: "hv"},
       hovertemplate: `%{x:.1f} s: %{y:.4g} ${force.unit}<extra></extra>`},
      {type: "scatter", mode: "lines", name: "planned RPM", x: ahead, y: scaled("rotary_speed", plan.omega_rad_s), yaxis: "y2",
       line: {color: "#81c784", shape: "hv"}, hovertemplate: "%{x:.1f} s: %{y:.0f} rpm<extra></extra>"},
    ], layout, PLOT_CONFIG);
  }
  // An envelope's (or the runtime's) reason, SI in its text, in the page's units: "WOB 150000 N
  // above 118100 N" reads "WOB 150 kN above 118.1 kN"; rates, torques, speeds and ROP likewise.
  const NUMBER = "-?(?:inf|\\d+(?:\\.\\d+)?(?:e[+-]?\\d+)?)";
  const sig4 = v => (Number.isFinite(v) ? String(Number(v.toPrecision(4))) : v > 0 ? "∞" : "−∞");
  const SI_UNITS = [["N·m", "surface_torque", ""], ["N/s", "wob", "/s"], ["N", "wob", ""], ["rad/s²", "rotary_speed", "/s"],
                    ["rad/s", "rotary_speed", ""], ["m/s", "rop", ""]];
  const SI_TEXT = new RegExp(`(\\[${NUMBER}, ${NUMBER}\\]|${NUMBER}) (${SI_UNITS.map(u => u[0].replace("/", "\\/")).join("|")})(?![A-Za-z·/²])`, "g");
  function inPageUnits(text) {
    return text.replace(SI_TEXT, (match, numbers, unit) => {
      const [, track, per] = SI_UNITS.find(u => u[0] === unit);
      const d = display(track);
      if (!d.unit) return match;           // the track registry is not loaded: keep SI
      const shown = numbers.replace(new RegExp(NUMBER, "g"), v => sig4(Number(v.replace("inf", "Infinity")) * d.factor));
      return `${shown} ${d.unit}${per}`;
    });
  }
  // Advisories and audit events on one clock, the twin's (rig time, UTC; index.html says so).
  const clock = s => new Date(s * 1000).toISOString().slice(11, 19);
  function renderAdvisories() {
    renderAlarmBanner();
    $("advisories").replaceChildren(...data.advisories.slice(-50).reverse().map(a => element("li", {"data-severity": a.severity},
      element("div", {class: "meta"}, `${clock(a.time_s)} · ${a.severity} · ${a.code} · certainty ${(a.certainty * 100).toFixed(0)} %`),
      element("div", {}, inPageUnits(a.message)),
      ...(a.why.length ? [element("details", {}, element("summary", {}, "why"), element("ul", {}, ...a.why.map(w => element("li", {}, w))))] : []))));
  }
  // The newest alarm not yet acknowledged on this page, in a red banner; a new alarm brings it back.
  const acknowledged = new Set();
  const alarmKey = a => `${a.time_s}|${a.code}`;
  function renderAlarmBanner() {
    const open = data.advisories.filter(a => a.severity === "alarm" && !acknowledged.has(alarmKey(a)));
    $("alarm-banner").hidden = !open.length;
    if (!open.length) return;
    const a = open[open.length - 1], more = open.length > 1 ? ` (and ${open.length - 1} more)` : "";
    $("alarm-text").textContent = `${clock(a.time_s)} ALARM ${a.code}: ${inPageUnits(a.message)}${more}`;
  }
  function acknowledgeAlarms() {
    for (const a of data.advisories) if (a.severity === "alarm") acknowledged.add(alarmKey(a));
    renderAlarmBanner();
  }
  // An action that did what was asked: accepted, or a disengage that disengaged.
  const succeeded = r => r.accepted || r.status === "disengaged";
  function renderAudit() {
    $("audit").replaceChildren(...data.audit.slice(-30).reverse().map(e => element("li",
      {"data-outcome": e.accepted ? "accepted" : succeeded(e) ? "done" : "refused"},
      element("span", {class: "meta"}, `${clock(e.time_s)} ${e.user || "anonymous"} · ${e.action} · ${e.status}`),
      e.reasons.length ? element("div", {}, e.reasons.map(inPageUnits).join("; ")) : "")));
  }
  function renderWells() {
    const select = $("well");
    const names = [...data.wells].sort();
    if (select.options.length !== names.length || names.some((n, i) => select.options[i].value !== n)) {
      select.replaceChildren(...names.map(n => element("option", {value: n}, n)));
    }
    if (ui.well) select.value = ui.well;
  }

  // Redrawing a log is costly (tens of ms), so the logs are redrawn on a timer, only when new
  // data came: the time log at most every RENDER_MS.time, the depth log every RENDER_MS.depth.
  function renderTick() {
    if (document.hidden || !window.Plotly) return;
    const now = Date.now();
    if (dirty.time) { dirty.time = false; renderTimeTracks(); renderReadouts(); renderAutodriller(); }
    if (dirty.depth && now - lastDepthRender >= RENDER_MS.depth) { dirty.depth = false; lastDepthRender = now; renderDepthTracks(); }
    if (data.stabilityMap && now - lastMapRender >= RENDER_MS.map) { lastMapRender = now; renderStabilityMap(); }
  }
  function markDirty(depthToo) { dirty.time = true; if (depthToo) dirty.depth = true; }

  // --- messages ----------------------------------------------------------------------------------
  function pushBounded(list, item) {
    list.push(item);
    if (list.length > MAX_LIST) list.splice(0, list.length - MAX_LIST);
  }
  function takeSnapshot(snapshot) {
    data.audit = snapshot.audit;
    for (const name of Object.keys(snapshot.wells)) data.wells.add(name);
    const w = ui.well && snapshot.wells[ui.well];
    data.latest = w ? w.latest : {};
    data.setpoint = w ? w.setpoint : null;
    data.controller = w ? w.controller : null;
    data.advisories = w ? w.advisories : [];
    data.stabilityMap = w ? w.stability_map : null;
  }
  function onHello(message) {
    link.retry = 0;
    setConnection("live", "live");
    ui.well = message.well || ui.well;
    const published = Object.keys(message.snapshot.wells).sort();
    if (!ui.well && published.length) { ui.well = published[0]; resync(""); return; }   // several wells: show the first
    takeSnapshot(message.snapshot);
    data.time = fromHistory(message.history, "time_s");
    data.depth = fromHistory(message.depth_history, "depth_m");
    renderWells(); renderAdvisories(); renderAudit(); renderStabilityMap(); markDirty(true);
  }
  function onUpdate(m) {
    if (m.well && !data.wells.has(m.well)) { data.wells.add(m.well); renderWells(); }
    if (m.type === "audit") { pushBounded(data.audit, m); renderAudit(); return; }
    if (m.type === "missed") { resync(`this screen fell behind and missed ${m.count} updates: reloading`); return; }
    if (!ui.well && m.well) { ui.well = m.well; renderWells(); }
    if (m.well !== ui.well) return;
    switch (m.type) {
      case "frames": {
        const start = m.seq.findIndex(s => s > data.time.seq);
        appendRows(data.time, m.time_s, m.values, start < 0 ? m.seq.length : start);
        data.time.seq = Math.max(data.time.seq, m.seq[m.seq.length - 1]);
        trimRows(data.time, m.time_s[m.time_s.length - 1] - ui.windowS, MAX_ROWS);
        m.time_s.forEach((t, i) => {
          for (const [name, col] of Object.entries(m.values)) if (col[i] !== null) data.latest[name] = {value: col[i], time_s: t};
        });
        link.lastReceipt = Date.now();
        break;
      }
      case "depth": {
        const values = Object.fromEntries(Object.entries(m.values).map(([k, v]) => [k, [v]]));
        const last = data.depth.index.length ? data.depth.index[data.depth.index.length - 1] : -Infinity;
        appendRows(data.depth, [m.depth_m], values, m.depth_m > last ? 0 : 1);
        trimRows(data.depth, m.depth_m - DEPTH_METRES, MAX_ROWS);
        markDirty(true);
        break;
      }
      case "setpoints":
        data.setpoint = m;
        data.latest.wob_setpoint = {value: m.wob_n, time_s: m.time_s};
        data.latest.rotary_speed_setpoint = {value: m.omega_rad_s, time_s: m.time_s};
        renderStabilityMap();
        break;
      case "controller": data.controller = m; break;
      case "advisory": pushBounded(data.advisories, m); renderAdvisories(); break;
      case "stability_map": data.stabilityMap = m; renderStabilityMap(); break;
    }
    markDirty(false);
  }
  function onMessage(event) {
    const message = JSON.parse(event.data);
    if (message.type === "hello") onHello(message);
    else if (message.type === "batch") message.messages.forEach(onUpdate);
    else if (message.type === "error") showNotice(message.detail);
  }

  // --- connection --------------------------------------------------------------------------------
  function setConnection(state, text) { const el = $("conn"); el.dataset.state = state; el.textContent = text; }
  function showNotice(text) { $("notice").textContent = text; }
  // A read was refused (401, or the websocket closed with 4401): a held token is dead, so drop
  // it and show the log-in form; logging in reconnects.
  function waitForLogin() {
    if (session.token) setSession(null, null);
    link.waitingForLogin = true;
    setConnection("login", "log in to view");
  }
  function retryLater() {
    const delay = Math.min(3000, 500 * 2 ** link.retry++);
    setConnection("reconnecting", `reconnecting in ${(delay / 1000).toFixed(1)} s`);
    link.timer = setTimeout(connect, delay);
  }
  async function connect() {
    clearTimeout(link.timer);
    link.waitingForLogin = false;
    setConnection("connecting", "connecting");
    if (!Object.keys(data.tracks).length) {
      let loaded;
      try { loaded = await loadTracks(); } catch (error) { showNotice(String(error)); retryLater(); return; }
      if (!loaded) { waitForLogin(); return; }
    }
    const ws = new WebSocket(`${location.protocol === "https:" ? "wss" : "ws"}://${location.host}/ws`);
    link.ws = ws;
    ws.onopen = () => ws.send(JSON.stringify({type: "hello", token: session.token, well: ui.well, seconds: ui.windowS,
                                              metres: DEPTH_METRES, tracks: TRACK_NAMES}));
    ws.onmessage = onMessage;
    ws.onclose = event => {
      if (link.ws !== ws) return;
      link.ws = null;
      if (event.code === 4401) { waitForLogin(); return; }
      retryLater();
    };
  }
  function resync(reason) {
    if (reason) showNotice(reason);
    if (link.ws) link.ws.close(); else connect();
  }
  setInterval(() => {
    $("age").textContent = link.lastReceipt === null ? "no data yet"
      : `last frame received ${((Date.now() - link.lastReceipt) / 1000).toFixed(1)} s ago`;
  }, 500);

  // --- log-in and actions ------------------------------------------------------------------------
  function detailText(payload, status) {
    const d = payload && payload.detail;
    if (Array.isArray(d)) return d.map(e => `${(e.loc || []).slice(1).join(".")}: ${e.msg}`).join("; ");
    return d || `HTTP ${status}`;
  }
  function setSession(token, user) {
    session.token = token; session.user = user;
    if (token) { sessionStorage.setItem("drilltwin.token", token); sessionStorage.setItem("drilltwin.user", user); }
    else { sessionStorage.removeItem("drilltwin.token"); sessionStorage.removeItem("drilltwin.user"); }
    $("login-form").hidden = Boolean(token);
    $("session").hidden = !token;
    $("session-user").textContent = token ? `logged in: ${user}` : "";
  }
  function showResult(text, outcome) { const el = $("action-result"); el.textContent = text; el.dataset.outcome = outcome; }

  async function post(path, body) {
    const headers = {"Content-Type": "application/json"};
    if (session.token) headers.Authorization = `Bearer ${session.token}`;
    const response = await fetch(path, {method: "POST", headers, body: JSON.stringify(body)});
    return {response, payload: await response.json().catch(() => null)};
  }
  // done(payload): whether the action did what was asked (a disengage answers "disengaged").
  async function act(label, path, body, done = p => p.accepted) {
    showResult(`${label}: sent…`, "pending");
    let reply;
    try { reply = await post(path, Object.assign({well: ui.well}, body)); }
    catch (error) { showResult(`${label} failed: ${error}`, "error"); return; }
    const {response, payload} = reply;
    if (response.status === 401) {
      if (session.token) setSession(null, null);
      showResult(`${label} refused (401): ${detailText(payload, 401)}`, "refused");
      return;
    }
    if (!response.ok) { showResult(`${label} failed (${response.status}): ${detailText(payload, response.status)}`, "error"); return; }
    const ok = done(payload), word = payload.accepted ? "accepted" : ok ? "done" : "refused";
    const status = payload.status === word ? "" : ` (${payload.status})`;
    const c = payload.command;
    const command = `${ok ? "rig set point" : "the rig holds"} ${sig4(c.wob_n * display("wob").factor)} ${display("wob").unit}, ` +
                    `${sig4(c.omega_rad_s * RPM_PER_RAD_S)} rpm`;
    const reasons = payload.reasons.map(r => `\n${inPageUnits(r)}`).join("");
    showResult(`${label}: ${word}${status}; ${command}${reasons}`, ok ? "accepted" : "refused");
  }

  $("login-form").addEventListener("submit", async event => {
    event.preventDefault();
    let reply;
    try { reply = await post("/api/login", {username: $("username").value, password: $("password").value}); }
    catch (error) { showResult(`log-in failed: ${error}`, "error"); return; }
    const {response, payload} = reply;
    if (!response.ok) { showResult(`log-in refused (${response.status}): ${detailText(payload, response.status)}`, "refused"); return; }
    $("password").value = "";
    setSession(payload.token, payload.user);
    showResult(`logged in as ${payload.user}`, "accepted");
    if (link.waitingForLogin) connect();
  });
  $("logout-button").addEventListener("click", async () => {
    try { await post("/api/logout", {}); } finally { setSession(null, null); showResult("logged out", "none"); }
  });
  $("engage").addEventListener("click", () => act("Engage", "/api/autodriller/engage", {}));
  $("disengage").addEventListener("click", () => act("Disengage", "/api/autodriller/disengage", {}, succeeded));
  $("manual").addEventListener("click", () => act("Take over", "/api/autodriller/manual", {}));
  $("setpoint-form").addEventListener("submit", event => {
    event.preventDefault();
    const wob = Number($("propose-wob").value), rpm = Number($("propose-rpm").value);
    act("Set point", "/api/setpoints", {wob_n: wob / display("wob").factor, omega_rad_s: rpm / RPM_PER_RAD_S});
  });

  // --- view options ------------------------------------------------------------------------------
  $("force-unit").value = ui.forceUnit;
  $("force-unit").addEventListener("change", event => {
    ui.forceUnit = event.target.value;
    localStorage.setItem("drilltwin.forceUnit", ui.forceUnit);
    renderStabilityMap(); renderScaleControls(); markDirty(true);
  });
  $("alarm-ack").addEventListener("click", acknowledgeAlarms);
  $("window").addEventListener("change", event => { ui.windowS = Number(event.target.value); resync(""); });
  $("well").addEventListener("change", event => {
    ui.well = event.target.value;
    data.time = newSeries(); data.depth = newSeries();
    resync("");
  });

  document.addEventListener("visibilitychange", () => markDirty(true));
  // The logs fill what the header, the alarm banner and the readouts leave: redrawn at a new size.
  const resized = new ResizeObserver(entries => { for (const e of entries) if (e.target.data) Plotly.Plots.resize(e.target); });
  for (const id of ["time-tracks", "depth-tracks"]) resized.observe($(id));
  setInterval(renderTick, RENDER_MS.time);
  setSession(session.token, session.user);
  connect();
})();
