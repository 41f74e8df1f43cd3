// The runs table of a drumval batch index: a click on a header sorts the
// rows by that column (again: the other way), numbers as numbers, names in
// natural order, empty cells last; the text box keeps the rows holding
// every word typed, the selects those of a status, a direction ("orbit
// disagrees": the stated and the orbit's differ) and a machine. A
// machine's button in the per-machine table filters to it. No request.
(function () {
  "use strict";
  var table = document.getElementById("runs");
  if (!table) { return; }
  var body = table.tBodies[0];
  var rows = Array.prototype.slice.call(body.rows);
  var heads = Array.prototype.slice.call(table.tHead.rows[0].cells);
  var q = document.getElementById("q");
  var fStatus = document.getElementById("f-status");
  var fDirection = document.getElementById("f-direction");
  var fMachine = document.getElementById("f-machine");
  var shown = document.getElementById("shown");
  var texts = new Map(rows.map(function (r) { return [r, r.textContent.toLowerCase()]; }));
  var sortKey = null;
  var sortDir = 1;

  function value(row, key, numeric) {
    var c = row.querySelector('[data-c="' + key + '"]');
    if (!c) { return null; }
    var v = c.getAttribute("data-v");
    if (v === null) { v = c.textContent; }
    if (v === "") { return null; }
    if (numeric) {
      var x = parseFloat(v);
      return isNaN(x) ? null : x;
    }
    return v;
  }

  function sortBy(th) {
    var key = th.getAttribute("data-k");
    var numeric = th.getAttribute("data-t") === "n";
    sortDir = sortKey === key ? -sortDir : 1;
    sortKey = key;
    var keyed = rows.map(function (r, i) { return [value(r, key, numeric), i, r]; });
    keyed.sort(function (a, b) {
      if (a[0] === null || b[0] === null) {
        return a[0] === b[0] ? a[1] - b[1] : (a[0] === null ? 1 : -1);
      }
      var c = numeric ? a[0] - b[0]
        : a[0].localeCompare(b[0], undefined, { numeric: true, sensitivity: "base" });
      return c !== 0 ? sortDir * c : a[1] - b[1];
    });
    rows = keyed.map(function (k) { return k[2]; });
    rows.forEach(function (r) { body.appendChild(r); });
    heads.forEach(function (h) { h.removeAttribute("aria-sort"); });
    th.setAttribute("aria-sort", sortDir > 0 ? "ascending" : "descending");
  }

  function keep(r, text, words) {
    var d = r.getAttribute("data-direction");
    var o = r.getAttribute("data-orbit");
    var dv = fDirection.value;
    return words.every(function (w) { return text.indexOf(w) >= 0; }) &&
      (!fStatus.value || r.getAttribute("data-status") === fStatus.value) &&
      (!dv || (dv === "disagree" ? (o !== "" && d !== o) : d === dv)) &&
      (!fMachine || !fMachine.value || r.getAttribute("data-machine") === fMachine.value);
  }

  function filter() {
    var words = q.value.toLowerCase().split(/\s+/).filter(Boolean);
    var n = 0;
    rows.forEach(function (r) {
      var on = keep(r, texts.get(r), words);
      r.hidden = !on;
      if (on) { n += 1; }
    });
    shown.textContent = n + " of " + rows.length + " runs shown";
  }

  heads.forEach(function (th) {
    th.addEventListener("click", function () { sortBy(th); });
  });
  [q, fStatus, fDirection, fMachine].forEach(function (el) {
    if (el) {
      el.addEventListener("input", filter);
      el.addEventListener("change", filter);
    }
  });
  document.getElementById("reset").addEventListener("click", function () {
    q.value = "";
    fStatus.value = "";
    fDirection.value = "";
    if (fMachine) { fMachine.value = ""; }
    filter();
  });
  Array.prototype.forEach.call(document.querySelectorAll("button.pick"), function (b) {
    b.addEventListener("click", function () {
      if (fMachine) { fMachine.value = b.getAttribute("data-machine"); }
      filter();
      table.scrollIntoView();
    });
  });
  filter();
})();
