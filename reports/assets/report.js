// Draws every .pf-chart placeholder with uPlot from the specifications in #pf-charts and the
// shared series in #pf-data, then reports in #pf-status (and the title) that all were drawn.
(function () {
  "use strict";
  var status = document.getElementById("pf-status");
  var data = JSON.parse(document.getElementById("pf-data").textContent);
  var specs = JSON.parse(document.getElementById("pf-charts").textContent);
  var drawn = {};
  var drawnCount = 0;
  var plots = [];

  function markDrawn(index) {
    if (drawn[index]) return;
    drawn[index] = true;
    drawnCount += 1;
    status.setAttribute("data-charts-drawn", String(drawnCount));
    if (drawnCount === specs.length && window.pfErrors.length === 0) {
      status.setAttribute("data-status", "ok");
      status.textContent = "All " + specs.length + " charts drawn.";
      document.title = document.title + " [ok]";
    }
  }

  function ticks(spec) {
    if (!spec.x_ticks.length) return {};
    var positions = spec.x_ticks.map(function (t) { return t.pos; });
    var labels = {};
    spec.x_ticks.forEach(function (t) { labels[t.pos] = t.label; });
    return {
      splits: function () { return positions; },
      values: function (u, splits) { return splits.map(function (v) { return labels[v] || ""; }); },
      grid: { show: false },
    };
  }

  // Tick labels with as many decimals as the tick step needs (uPlot's default rounds small
  // gains such as 0.0012 1/N to "0.001"), and exponents for very small or large values.
  function tickValues(u, splits, axisIndex, space, step) {
    var largest = 0;
    splits.forEach(function (v) { largest = Math.max(largest, Math.abs(v)); });
    if (!(step > 0) || largest === 0) return splits.map(function (v) { return String(v); });
    if (largest >= 1e6 || largest < 1e-3) {
      var digits = Math.max(1, Math.min(6, Math.ceil(Math.log10(largest / step) + 1e-9) + 1));
      return splits.map(function (v) { return v === 0 ? "0" : v.toPrecision(digits); });
    }
    var decimals = Math.max(0, Math.min(8, Math.ceil(-Math.log10(step) - 1e-9)));
    return splits.map(function (v) { return v.toFixed(decimals); });
  }

  function axisSize(u, values) {
    if (!values) return 50;
    var longest = 0;
    values.forEach(function (v) { longest = Math.max(longest, String(v).length); });
    return Math.max(50, 28 + 7 * longest);
  }

  function seriesOptions(spec, s) {
    var out = { label: s.label, stroke: s.color, width: spec.bars ? 1 : 1.25, scale: s.scale, spanGaps: !spec.bars };
    if (s.dashed) out.dash = [6, 4];
    if (spec.bars) {
      out.fill = s.color + "b0";
      out.paths = uPlot.paths.bars({ size: [0.9, 60] });
      out.points = { show: false };
    } else if (s.points) {
      out.paths = function () { return null; };
      out.points = { show: true, size: 4, stroke: s.color, fill: s.color };
    } else {
      out.points = { show: false };
    }
    return out;
  }

  function options(spec, index, width) {
    var series = [{ label: spec.x_label }];
    spec.series.forEach(function (s) { series.push(seriesOptions(spec, s)); });
    var xAxis = Object.assign({ label: spec.x_label }, ticks(spec));
    var yAxis = { label: spec.y_label, scale: "y", size: axisSize };
    if (!spec.log_y) yAxis.values = tickValues;
    if (!spec.x_ticks.length) xAxis.values = tickValues;
    var axes = [xAxis, yAxis];
    var scales = { x: { time: false }, y: { distr: spec.log_y ? 3 : 1 } };
    if (spec.y2_label) {
      axes.push({ label: spec.y2_label, scale: "y2", side: 1, grid: { show: false }, size: axisSize, values: tickValues });
      scales.y2 = {};
    }
    if (spec.bars) {
      var n = data[spec.x].length;
      scales.x.range = function () { return [-0.5, n - 0.5]; };
      scales.y.range = function (u, min, max) { return [Math.min(0, min), max > 0 ? max * 1.08 : 1]; };
    }
    var opts = {
      title: spec.title, width: width, height: spec.height, series: series, axes: axes, scales: scales,
      legend: { show: spec.legend !== false, live: spec.live_legend },
      hooks: { draw: [function () { markDrawn(index); }] },
    };
    if (spec.sync) opts.cursor = { sync: { key: spec.sync } };
    if (spec.bars) opts.cursor = { drag: { x: false, y: false } };
    return opts;
  }

  function chartWidth(element) {
    return Math.max(320, Math.floor(element.getBoundingClientRect().width) || 900);
  }

  var elements = document.querySelectorAll(".pf-chart");
  for (var i = 0; i < elements.length; i++) {
    var element = elements[i];
    var index = Number(element.getAttribute("data-chart"));
    var spec = specs[index];
    try {
      var columns = [data[spec.x]].concat(spec.series.map(function (s) { return data[s.data]; }));
      plots.push({ element: element, plot: new uPlot(options(spec, index, chartWidth(element)), columns, element) });
    } catch (error) {
      window.pfFail("chart " + index + " (" + spec.title + "): " + (error && error.message ? error.message : error));
    }
  }
  if (specs.length === 0 && window.pfErrors.length === 0) {
    status.setAttribute("data-status", "ok");
    status.textContent = "No charts in this report.";
  }
  var resizeTimer = null;
  window.addEventListener("resize", function () {
    clearTimeout(resizeTimer);
    resizeTimer = setTimeout(function () {
      plots.forEach(function (p) { p.plot.setSize({ width: chartWidth(p.element), height: p.plot.height }); });
    }, 150);
  });
})();
