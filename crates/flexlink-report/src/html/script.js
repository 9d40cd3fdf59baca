
(function () {
  "use strict";
  var status = { errors: [], frames_drawn: 0, advanced: false, slider_moved: false,
                 figures: 0, figures_rendered: 0, animation: false, done: false };
  window.flexlinkStatus = status;
  window.addEventListener("error", function (e) { status.errors.push(String(e.message)); publish(); });
  document.addEventListener("securitypolicyviolation", function (e) {
    status.errors.push("blocked: " + e.blockedURI); publish(); });
  function publish() {
    var el = document.getElementById("selftest");
    if (el) { el.textContent = JSON.stringify(status); }
  }
  function countFigures() {
    var figs = document.querySelectorAll("figure svg");
    status.figures = figs.length;
    status.figures_rendered = 0;
    for (var i = 0; i < figs.length; i++) {
      var b = figs[i].getBoundingClientRect();
      if (b.width > 0 && b.height > 0 && figs[i].querySelector("path, polyline, rect, line")) {
        status.figures_rendered += 1;
      }
    }
  }
  var player = null;
  var dataEl = document.getElementById("animation-data");
  if (dataEl) { player = animate(JSON.parse(dataEl.textContent)); status.animation = true; }

  function animate(d) {
    var beam = document.getElementById("beam"), tip = document.getElementById("tip");
    var rigid = document.getElementById("rigid"), ref = document.getElementById("ref");
    var slider = document.getElementById("slider"), play = document.getElementById("play");
    var n = d.t.length, k = 0, timer = null, L = d.length_m, E = d.exaggeration;
    var scale = 1.0 / L;
    document.getElementById("exaggeration").textContent = "\u00d7 " + E;
    ref.setAttribute("x2", Math.cos(d.theta_ref)); ref.setAttribute("y2", Math.sin(d.theta_ref));
    var traces = [trace("trace-theta", d.trace.t, d.trace.theta, "\u03b8 (rad)"),
                  trace("trace-u", d.trace.t, d.trace.u, d.trace.u_label || "\u03c4 (N m)")];
    function draw(i) {
      k = i;
      var th = d.theta[i], c = Math.cos(th), s = Math.sin(th), w = d.w[i], pts = [];
      for (var j = 0; j < d.x.length; j++) {
        var x = d.x[j] * scale, y = w[j] * E * scale;
        pts.push((x * c - y * s).toFixed(4) + "," + (x * s + y * c).toFixed(4));
      }
      beam.setAttribute("points", pts.join(" "));
      var last = pts[pts.length - 1].split(",");
      tip.setAttribute("cx", last[0]); tip.setAttribute("cy", last[1]);
      rigid.setAttribute("x2", c.toFixed(4)); rigid.setAttribute("y2", s.toFixed(4));
      slider.value = String(i);
      document.getElementById("time").textContent = "t = " + d.t[i].toFixed(3) + " s";
      document.getElementById("angle").textContent = "\u03b8 = " + th.toFixed(4) + " rad, w(L) = "
        + w[w.length - 1].toExponential(2) + " m";
      for (var m = 0; m < traces.length; m++) { traces[m](d.t[i]); }
      status.frames_drawn += 1;
    }
    function tick() { draw((k + 1) % n); }
    function start() { if (!timer) { timer = setInterval(tick, 40); play.textContent = "pause"; } }
    function stop() { if (timer) { clearInterval(timer); timer = null; play.textContent = "play"; } }
    play.addEventListener("click", function () { if (timer) { stop(); } else { start(); } });
    slider.addEventListener("input", function () { stop(); draw(parseInt(slider.value, 10)); });
    draw(0);
    return { frame: function () { return k; }, start: start, stop: stop, n: n, slider: slider };
  }

  function trace(id, t, y, label) {
    var svg = document.getElementById(id), W = 400, H = 120, pad = 34;
    var t0 = t[0], t1 = t[t.length - 1] || 1, lo = Math.min.apply(null, y), hi = Math.max.apply(null, y);
    if (hi <= lo) { hi = lo + 1; }
    function X(v) { return pad + (W - pad - 6) * (v - t0) / ((t1 - t0) || 1); }
    function Y(v) { return H - 18 - (H - 30) * (v - lo) / (hi - lo); }
    var pts = [];
    for (var i = 0; i < t.length; i++) { pts.push(X(t[i]).toFixed(1) + "," + Y(y[i]).toFixed(1)); }
    var ns = "http://www.w3.org/2000/svg";
    function el(name, attrs, text) {
      var e = document.createElementNS(ns, name);
      for (var a in attrs) { e.setAttribute(a, attrs[a]); }
      if (text) { e.textContent = text; }
      svg.appendChild(e); return e;
    }
    el("polyline", { points: pts.join(" ") });
    el("text", { x: 4, y: 12 }, label);
    el("text", { x: 4, y: H - 20 }, lo.toPrecision(3));
    el("text", { x: 4, y: 26 }, hi.toPrecision(3));
    // Time ticks: the start, the middle and the end of the run.
    [t0, 0.5 * (t0 + t1), t1].forEach(function (v, j) {
      el("line", { "class": "tick", x1: X(v), x2: X(v), y1: H - 18, y2: H - 14 });
      el("text", { x: X(v), y: H - 4, "text-anchor": ["start", "middle", "end"][j] }, String(Math.round(v * 100) / 100));
    });
    el("text", { x: W - 6, y: H - 22, "text-anchor": "end" }, "t (s)");
    var cursor = el("line", { "class": "cursor", x1: X(t0), x2: X(t0), y1: 6, y2: H - 18 });
    return function (now) { var x = X(now).toFixed(1); cursor.setAttribute("x1", x); cursor.setAttribute("x2", x); };
  }

  function selfTest() {
    countFigures();
    if (!player) { status.done = true; publish(); return; }
    var before = player.frame();
    player.start();
    setTimeout(function () {
      player.stop();
      status.advanced = player.frame() !== before && status.frames_drawn > 5;
      var target = Math.floor(player.n / 2);
      player.slider.value = String(target);
      player.slider.dispatchEvent(new Event("input"));
      status.slider_moved = player.frame() === target;
      status.done = true;
      publish();
    }, 1000);
  }
  publish();
  if (location.hash === "#run-selftest") {
    document.getElementById("selftest").hidden = false;
    selfTest();
  }
})();
