/* linearity 3D viewer: plain JavaScript + a 2D canvas (no WebGL, no libraries, no network).
   Data: joint tree (parents, placements, axes, kinds, limits), meshes / lines / markers in
   joint frames (see linearity/view/scene.py).  Forward kinematics as Pinocchio's:
   T_j = T_parent * placement_j * motion_j(q_j).  Painter's algorithm with flat shading.
   URL fragment: #q=0.1,0.2,...&az=-60&el=22  sets the joints (rad or m) and the view (deg);
   #slide=J:VALUE moves slider J (0-based) to VALUE through its input event (used by tests);
   #level=I shows the springs of payload level I (1-based) of an adjustable design. */
(function () {
  "use strict";
  function mul(A, B) {  // 4x4 row-major
    var C = new Array(16);
    for (var i = 0; i < 4; i++) for (var j = 0; j < 4; j++) {
      var s = 0; for (var k = 0; k < 4; k++) s += A[4 * i + k] * B[4 * k + j]; C[4 * i + j] = s;
    }
    return C;
  }
  function motion(kind, a, q) {
    var M = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1];
    if (kind === "revolute") {
      var c = Math.cos(q), s = Math.sin(q), t = 1 - c, x = a[0], y = a[1], z = a[2];
      M[0] = c + x * x * t; M[1] = x * y * t - z * s; M[2] = x * z * t + y * s;
      M[4] = y * x * t + z * s; M[5] = c + y * y * t; M[6] = y * z * t - x * s;
      M[8] = z * x * t - y * s; M[9] = z * y * t + x * s; M[10] = c + z * z * t;
    } else { M[3] = a[0] * q; M[7] = a[1] * q; M[11] = a[2] * q; }
    return M;
  }
  function xf(M, p) {
    return [M[0] * p[0] + M[1] * p[1] + M[2] * p[2] + M[3], M[4] * p[0] + M[5] * p[1] + M[6] * p[2] + M[7],
            M[8] * p[0] + M[9] * p[1] + M[10] * p[2] + M[11]];
  }
  function sub(a, b) { return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]; }
  function dot(a, b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
  function cross(a, b) { return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]; }
  function norm(a) { var l = Math.sqrt(dot(a, a)) || 1; return [a[0] / l, a[1] / l, a[2] / l]; }
  function rgb(c, s) {
    return "rgb(" + Math.round(255 * Math.min(1, c[0] * s)) + "," + Math.round(255 * Math.min(1, c[1] * s)) + "," +
      Math.round(255 * Math.min(1, c[2] * s)) + ")";
  }

  function Viewer(root, D) {
    var self = this;
    this.D = D; this.q = D.q.slice(); this.az = -60; this.el = 22; this.zoom = 1; this.level = 1;
    this.hidden = {collision: true};
    var canvas = root.querySelector("canvas"), ctx = canvas.getContext("2d");
    var state = root.querySelector(".lv-state");
    var sliders = [];
    var box = root.querySelector(".lv-sliders");
    D.joints.forEach(function (name, j) {
      var row = document.createElement("label"); row.className = "lv-row";
      var span = document.createElement("span"); span.className = "lv-name"; span.textContent = name;
      var inp = document.createElement("input"); inp.type = "range";
      inp.min = D.lower[j]; inp.max = D.upper[j]; inp.step = (D.upper[j] - D.lower[j]) / 1000; inp.value = self.q[j];
      var val = document.createElement("span"); val.className = "lv-val";
      inp.addEventListener("input", function () { self.q[j] = parseFloat(inp.value); self.draw(); });
      row.appendChild(span); row.appendChild(inp); row.appendChild(val); box.appendChild(row);
      sliders.push([inp, val]);
    });
    var levelSel = root.querySelector(".lv-level");   // adjustable designs: springs of one payload level
    if (levelSel) levelSel.addEventListener("change", function () { self.level = parseInt(levelSel.value, 10); self.draw(); });
    root.querySelectorAll("input[data-group]").forEach(function (cb) {
      cb.addEventListener("change", function () { self.hidden[cb.dataset.group] = !cb.checked; self.draw(); });
    });
    this.frames = function (q) {
      var T = [[1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]];
      for (var j = 0; j < D.joints.length; j++)
        T.push(mul(mul(T[D.parents[j]], D.placements[j]), motion(D.kinds[j], D.axes[j], q[j])));
      return T;
    };
    // view target and size from the first pose
    (function () {
      var T = self.frames(self.q), lo = [1e9, 1e9, 1e9], hi = [-1e9, -1e9, -1e9];
      function grow(p) { for (var k = 0; k < 3; k++) { lo[k] = Math.min(lo[k], p[k]); hi[k] = Math.max(hi[k], p[k]); } }
      grow([0, 0, 0]);
      D.meshes.forEach(function (m) { for (var i = 0; i < m.V.length; i += 3) grow(xf(T[m.frame], [m.V[i], m.V[i + 1], m.V[i + 2]])); });
      D.lines.forEach(function (l) { grow(xf(T[l.fa], l.a)); grow(xf(T[l.fb], l.b)); });
      self.target = [(lo[0] + hi[0]) / 2, (lo[1] + hi[1]) / 2, (lo[2] + hi[2]) / 2];
      self.radius = Math.max(0.05, 0.5 * Math.sqrt(dot(sub(hi, lo), sub(hi, lo))));
    })();
    this.draw = function () {
      var W = canvas.width, H = canvas.height, T = self.frames(self.q);
      ctx.fillStyle = "#fbfbfd"; ctx.fillRect(0, 0, W, H);
      var az = self.az * Math.PI / 180, el = self.el * Math.PI / 180, dist = 3.2 * self.radius / self.zoom;
      var dir = [Math.cos(el) * Math.cos(az), Math.cos(el) * Math.sin(az), Math.sin(el)];
      var cam = [self.target[0] + dist * dir[0], self.target[1] + dist * dir[1], self.target[2] + dist * dir[2]];
      var f = norm(sub(self.target, cam)), r = norm(cross(f, [0, 0, 1])), u = cross(r, f);
      var light = norm([-f[0] + 0.4 * u[0], -f[1] + 0.4 * u[1], -f[2] + 0.4 * u[2]]);
      var focal = 0.5 * Math.min(W, H) / Math.tan(17.5 * Math.PI / 180);
      function proj(p) { var d = sub(p, cam), z = dot(d, f); return [W / 2 + focal * dot(d, r) / z, H / 2 - focal * dot(d, u) / z, z]; }
      var tris = [];
      D.meshes.forEach(function (m) {
        if (self.hidden[m.group]) return;
        var M = T[m.frame], n = m.V.length / 3, P = new Array(n), Wp = new Array(n);
        for (var i = 0; i < n; i++) { Wp[i] = xf(M, [m.V[3 * i], m.V[3 * i + 1], m.V[3 * i + 2]]); P[i] = proj(Wp[i]); }
        for (var k = 0; k < m.F.length; k += 3) {
          var a = m.F[k], b = m.F[k + 1], c = m.F[k + 2];
          if (P[a][2] <= 0 || P[b][2] <= 0 || P[c][2] <= 0) continue;
          var nn = cross(sub(Wp[b], Wp[a]), sub(Wp[c], Wp[a])), ln = Math.sqrt(dot(nn, nn)) || 1;
          var s = 0.35 + 0.65 * Math.abs(dot(nn, light)) / ln;
          tris.push([(P[a][2] + P[b][2] + P[c][2]) / 3, P[a], P[b], P[c], rgb(m.rgba, s)]);
        }
      });
      tris.sort(function (x, y) { return y[0] - x[0]; });
      ctx.lineWidth = 0.6; ctx.lineJoin = "round";
      for (var t = 0; t < tris.length; t++) {
        var tr = tris[t];
        ctx.beginPath(); ctx.moveTo(tr[1][0], tr[1][1]); ctx.lineTo(tr[2][0], tr[2][1]); ctx.lineTo(tr[3][0], tr[3][1]);
        ctx.closePath(); ctx.fillStyle = tr[4]; ctx.strokeStyle = tr[4]; ctx.fill(); ctx.stroke();
      }
      var origins = [], springs = 0;
      D.lines.forEach(function (l) {
        if (self.hidden[l.group] || (l.level && l.level !== self.level)) return;
        var a = proj(xf(T[l.fa], l.a)), b = proj(xf(T[l.fb], l.b));
        if (a[2] <= 0 || b[2] <= 0) return;
        var cap = l.radius > 0;   // a capsule: a round-capped stroke of the projected diameter
        ctx.setLineDash(l.group === "spring" && !cap ? [6, 4] : []);
        ctx.strokeStyle = rgb(l.rgba, 1);
        ctx.lineWidth = cap ? Math.max(l.width, 4 * focal * l.radius / (a[2] + b[2])) : l.width;
        ctx.lineCap = cap ? "round" : "butt";
        ctx.beginPath(); ctx.moveTo(a[0], a[1]); ctx.lineTo(b[0], b[1]); ctx.stroke();
        ctx.lineCap = "butt";
        if (l.group === "spring") springs++;
      });
      ctx.setLineDash([]);
      D.markers.forEach(function (m) {
        if (self.hidden[m.group]) return;
        var p = proj(xf(T[m.frame], m.p)); if (p[2] <= 0) return;
        var s = m.size * 0.6;
        ctx.strokeStyle = rgb(m.rgba, 1); ctx.fillStyle = rgb(m.rgba, 1); ctx.lineWidth = 2.5;
        if (m.group === "com_before") { ctx.beginPath(); ctx.arc(p[0], p[1], s, 0, 2 * Math.PI); ctx.fill(); }
        else { ctx.beginPath(); ctx.moveTo(p[0] - s, p[1] - s); ctx.lineTo(p[0] + s, p[1] + s);
               ctx.moveTo(p[0] + s, p[1] - s); ctx.lineTo(p[0] - s, p[1] + s); ctx.stroke(); }
      });
      for (var j = 1; j < T.length; j++) origins.push([T[j][3], T[j][7], T[j][11]].map(function (v) { return +v.toFixed(6); }));
      sliders.forEach(function (s, j) {
        s[0].value = self.q[j];
        s[1].textContent = D.kinds[j] === "revolute" ? (self.q[j] * 180 / Math.PI).toFixed(1) + "°" : self.q[j].toFixed(4) + " m";
      });
      if (state) state.textContent = JSON.stringify({q: self.q, origins: origins, triangles: tris.length,
                                                     level: self.level, springs: springs});
    };
    var drag = null;
    canvas.addEventListener("mousedown", function (e) { drag = [e.clientX, e.clientY]; });
    window.addEventListener("mouseup", function () { drag = null; });
    window.addEventListener("mousemove", function (e) {
      if (!drag) return;
      self.az -= 0.4 * (e.clientX - drag[0]); self.el = Math.max(-89, Math.min(89, self.el + 0.4 * (e.clientY - drag[1])));
      drag = [e.clientX, e.clientY]; self.draw();
    });
    canvas.addEventListener("wheel", function (e) {
      e.preventDefault(); self.zoom *= Math.exp(-0.001 * e.deltaY); self.draw();
    }, {passive: false});
    canvas.addEventListener("touchstart", function (e) { if (e.touches.length === 1) drag = [e.touches[0].clientX, e.touches[0].clientY]; }, {passive: true});
    canvas.addEventListener("touchmove", function (e) {
      if (!drag || e.touches.length !== 1) return; e.preventDefault();
      var t = e.touches[0]; self.az -= 0.4 * (t.clientX - drag[0]); self.el = Math.max(-89, Math.min(89, self.el + 0.4 * (t.clientY - drag[1])));
      drag = [t.clientX, t.clientY]; self.draw();
    }, {passive: false});
    var reset = root.querySelector(".lv-reset");
    if (reset) reset.addEventListener("click", function () { self.q = D.q.slice(); self.az = -60; self.el = 22; self.zoom = 1; self.draw(); });
    this.applyHash = function () {
      var h = (location.hash || "").replace(/^#/, ""); if (!h) return;
      h.split("&").forEach(function (kv) {
        var p = kv.split("="), k = p[0], v = p[1] || "";
        if (k === "q") { v.split(",").forEach(function (x, j) { var n = parseFloat(x); if (j < self.q.length && isFinite(n)) self.q[j] = n; }); }
        if (k === "az" && isFinite(parseFloat(v))) self.az = parseFloat(v);
        if (k === "el" && isFinite(parseFloat(v))) self.el = parseFloat(v);
        if (k === "level" && levelSel && isFinite(parseInt(v, 10))) {
          levelSel.value = v; levelSel.dispatchEvent(new Event("change"));
        }
        if (k === "slide") {
          var jv = v.split(":"), j = parseInt(jv[0], 10), n = parseFloat(jv[1]);
          if (sliders[j] && isFinite(n)) {
            if (state) state.dataset.before = state.textContent;
            sliders[j][0].value = n; sliders[j][0].dispatchEvent(new Event("input"));
          }
        }
      });
    };
    window.addEventListener("hashchange", function () { self.applyHash(); self.draw(); });
    this.draw();
    this.applyHash();
    this.draw();
  }
  window.LinearityViewer = Viewer;
})();
