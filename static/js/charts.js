/* ShipLab charts: draws the figures of a results or overlay page from the JSON block the server
   put in the page (<script type="application/json" id="chart-data">). No inline script, no network:
   Plotly comes from /static/vendor. Every chart has a data table next to it in the HTML. */
(function () {
  "use strict";

  var COLORS = ["#0b4f8a", "#c25400", "#1d6b2a", "#7a1fa2", "#a4001c", "#00695c", "#5d4037", "#37474f"];
  var FONT = { family: "system-ui, -apple-system, 'Segoe UI', Roboto, 'DejaVu Sans', sans-serif", size: 13, color: "#1b1f24" };
  var CONFIG = { responsive: true, displaylogo: false, displayModeBar: false, scrollZoom: false };

  function baseLayout(extra) {
    var layout = {
      font: FONT,
      margin: { l: 60, r: 20, t: 40, b: 50 },
      paper_bgcolor: "#ffffff",
      plot_bgcolor: "#ffffff",
      showlegend: true,
      legend: { orientation: "h", x: 0, xanchor: "left", y: 1.02, yanchor: "bottom" },
      hovermode: "closest"
    };
    for (var key in extra) { if (Object.prototype.hasOwnProperty.call(extra, key)) { layout[key] = extra[key]; } }
    return layout;
  }

  function axis(title, extra) {
    var a = { title: { text: title }, zeroline: true, zerolinecolor: "#9aa4b1", gridcolor: "#e3e7ec", linecolor: "#6b7683", automargin: true };
    for (var key in extra) { if (Object.prototype.hasOwnProperty.call(extra, key)) { a[key] = extra[key]; } }
    return a;
  }

  function markDrawn(el) {
    el.setAttribute("data-drawn", "true");
    // A performance mark per chart, so bench/bench_pages.py can time navigation -> drawn chart.
    if (window.performance && performance.mark) { performance.mark("shiplab:chart:" + el.getAttribute("data-chart")); }
    document.dispatchEvent(new CustomEvent("shiplab:chart-drawn", { detail: { chart: el.getAttribute("data-chart") } }));
  }

  function draw(el, traces, layout) {
    return window.Plotly.newPlot(el, traces, layout, CONFIG).then(function () { markDrawn(el); });
  }

  /* Ship outline (pointed bow, square stern) centred on (x, y) with heading psi, in the plot's
     coordinates: horizontal = y (to starboard), vertical = x (original course). */
  function outlinePath(x, y, psiDeg, L, B) {
    var psi = psiDeg * Math.PI / 180;
    var c = Math.cos(psi), s = Math.sin(psi);
    var pts = [[0.5 * L, 0], [0.25 * L, 0.5 * B], [-0.5 * L, 0.5 * B], [-0.5 * L, -0.5 * B], [0.25 * L, -0.5 * B]];
    return pts.map(function (p, i) {
      var X = x + p[0] * c - p[1] * s;
      var Y = y + p[0] * s + p[1] * c;
      return (i === 0 ? "M" : "L") + Y.toFixed(2) + "," + X.toFixed(2);
    }).join(" ") + " Z";
  }

  function trajectory(el, data) {
    var s = data.series;
    var traces = [{ x: s.y_m, y: s.x_m, mode: "lines", name: data.labels.track, line: { color: COLORS[0], width: 2.5 } }];
    if (data.fixed_step) {
      traces.push({ x: data.fixed_step.y_m, y: data.fixed_step.x_m, mode: "lines+markers", name: data.labels.fixed_step, line: { color: COLORS[1], width: 1.5, dash: "dot" }, marker: { size: 4 }, visible: "legendonly" });
    }
    if (data.events.length) {
      traces.push({
        x: data.events.map(function (e) { return e.y_m; }),
        y: data.events.map(function (e) { return e.x_m; }),
        text: data.events.map(function (e) { return e.label; }),
        mode: "markers+text", textposition: "top center", name: data.labels.events,
        marker: { size: 10, color: COLORS[2], symbol: "diamond", line: { color: "#fff", width: 1 } },
        hovertemplate: "%{text}<br>x = %{y:.1f} m<br>y = %{x:.1f} m<extra></extra>"
      });
    }
    var shapes = data.outlines.map(function (o) {
      return { type: "path", xref: "x", yref: "y", path: outlinePath(o.x_m, o.y_m, o.psi_deg, data.length_m, data.beam_m), fillcolor: "rgba(11,79,138,0.12)", line: { color: "rgba(11,79,138,0.7)", width: 1 } };
    });
    var annotations = [];
    data.dimensions.forEach(function (d) {
      shapes.push({ type: "line", xref: "x", yref: "y", x0: d.from[1], y0: d.from[0], x1: d.to[1], y1: d.to[0], line: { color: "#4a5360", width: 1.5, dash: "dash" } });
      annotations.push({ xref: "x", yref: "y", axref: "x", ayref: "y", x: d.to[1], y: d.to[0], ax: d.from[1], ay: d.from[0], text: "", showarrow: true, arrowhead: 2, arrowside: "end+start", arrowsize: 1.2, arrowwidth: 1.5, arrowcolor: "#4a5360" });
      annotations.push({ xref: "x", yref: "y", x: (d.from[1] + d.to[1]) / 2, y: (d.from[0] + d.to[0]) / 2, text: d.label, showarrow: false, bgcolor: "rgba(255,255,255,0.85)", font: { size: 12, color: "#1b1f24" } });
    });
    var drawn = draw(el, traces, baseLayout({
      xaxis: axis(data.labels.y_axis, { constrain: "domain" }),
      yaxis: axis(data.labels.x_axis, { scaleanchor: "x", scaleratio: 1 }),
      shapes: shapes, annotations: annotations
    }));
    // The page's "show the fixed-step answer" checkbox also shows its track.
    var toggle = document.getElementById("fixed-step-toggle");
    if (toggle && data.fixed_step) {
      toggle.addEventListener("change", function () {
        window.Plotly.restyle(el, { visible: toggle.checked ? true : "legendonly" }, [1]);
      });
    }
    return drawn;
  }

  function timeChart(el, data, spec) {
    var s = data.series;
    var traces = spec.series.map(function (key, i) {
      var trace = { x: s.t_s, y: s[key], mode: "lines", name: data.labels[key] || key, line: { color: COLORS[i % COLORS.length], width: 2 } };
      if (spec.secondary && spec.secondary.indexOf(key) >= 0) { trace.yaxis = "y2"; trace.line.dash = "dot"; }
      return trace;
    });
    var layout = baseLayout({ xaxis: axis(data.labels.t_s), yaxis: axis(spec.y_title) });
    if (spec.secondary) { layout.yaxis2 = axis(spec.y2_title, { overlaying: "y", side: "right", zeroline: false, showgrid: false }); layout.margin.r = 60; }
    if (spec.zigzag && data.overshoots) {
      traces.push({
        x: data.overshoots.map(function (o) { return o.t_s; }), y: data.overshoots.map(function (o) { return o.psi_deg; }),
        text: data.overshoots.map(function (o) { return o.label; }), mode: "markers+text", textposition: "top center",
        name: data.labels.overshoots, marker: { size: 11, color: COLORS[4], symbol: "triangle-down" }
      });
      if (data.zigzag_heading_deg) {
        var h = data.zigzag_heading_deg;
        layout.shapes = [h, -h].map(function (v) { return { type: "line", xref: "paper", x0: 0, x1: 1, yref: "y", y0: v, y1: v, line: { color: "#6b7683", width: 1, dash: "dash" } }; });
      }
    }
    return draw(el, traces, layout);
  }

  function overlay(el, data) {
    var traces = data.runs.map(function (run, i) {
      return { x: run.y_m, y: run.x_m, mode: "lines", name: run.label, line: { color: COLORS[i % COLORS.length], width: 2.5, dash: ["solid", "dash", "dot", "dashdot"][i % 4] } };
    });
    return draw(el, traces, baseLayout({
      xaxis: axis(data.labels.y_axis, { constrain: "domain" }),
      yaxis: axis(data.labels.x_axis, { scaleanchor: "x", scaleratio: 1 })
    }));
  }

  function spiral(el, data) {
    var s = data.series;
    var traces = [{ x: s.rudder_deg, y: s.r_deg_s, mode: "lines+markers", name: data.labels.spiral_trace, line: { color: COLORS[0], width: 2 }, marker: { size: 8 } }];
    return draw(el, traces, baseLayout({ xaxis: axis(data.labels.spiral_x), yaxis: axis(data.labels.spiral_y) }));
  }

  var TIME_CHARTS = {
    heading: { series: ["psi_deg"], y_title_key: "deg" },
    yaw_rate: { series: ["r_deg_s"], y_title_key: "deg_s" },
    sway: { series: ["v_m_s", "drift_deg"], secondary: ["drift_deg"], y_title_key: "m_s", y2_title_key: "drift_axis" },
    rudder: { series: ["rudder_deg"], y_title_key: "deg" },
    zigzag: { series: ["psi_deg", "rudder_deg"], y_title_key: "deg", zigzag: true }
  };

  function drawAll() {
    var source = document.getElementById("chart-data");
    if (!source) { return; }
    var data = JSON.parse(source.textContent);
    var charts = document.querySelectorAll("[data-chart]");
    if (!window.Plotly) {
      charts.forEach(function (el) { el.setAttribute("data-drawn", "unavailable"); });
      return;
    }
    // One chart at a time, yielding to the browser in between: the trajectory (first in the
    // page) is on screen before the time histories are laid out.
    var queue = Array.prototype.slice.call(charts);
    function next() {
      var el = queue.shift();
      if (!el) { return; }
      var done = drawOne(el, data);
      Promise.resolve(done).then(function () { window.setTimeout(next, 0); });
    }
    next();
  }

  function drawOne(el, data) {
    el.textContent = "";
    var name = el.getAttribute("data-chart");
    if (name === "trajectory") { return trajectory(el, data); }
    if (name === "overlay") { return overlay(el, data); }
    if (name === "spiral") { return spiral(el, data); }
    var spec = TIME_CHARTS[name];
    if (!spec) { return null; }
    return timeChart(el, data, {
      series: spec.series, secondary: spec.secondary, zigzag: spec.zigzag,
      y_title: data.labels[spec.y_title_key], y2_title: spec.y2_title_key ? data.labels[spec.y2_title_key] : undefined
    });
  }

  if (document.readyState === "loading") { document.addEventListener("DOMContentLoaded", drawAll); } else { drawAll(); }
})();
