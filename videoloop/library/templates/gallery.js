/* videoloop gallery: filters by subject, motion and tag, kept in the URL hash
   (#subject=female&motion=walk&tag=slow) so a filtered view can be bookmarked.
   Plain JS, works from file://, makes no network requests. */
(function () {
  "use strict";
  var KEYS = ["subject", "motion", "tag"];

  function markImages() {
    var imgs = document.querySelectorAll("img");
    var bad = 0;
    for (var i = 0; i < imgs.length; i++) {
      var ok = imgs[i].complete && imgs[i].naturalWidth > 0;
      imgs[i].setAttribute("data-ok", ok ? "1" : "0");
      if (!ok) { imgs[i].classList.add("broken"); bad++; }
    }
    document.body.setAttribute("data-images-broken", String(bad));
  }

  function readHash() {
    var out = {};
    var text = window.location.hash.replace(/^#/, "");
    text.split("&").forEach(function (part) {
      var kv = part.split("=");
      if (kv.length === 2 && KEYS.indexOf(kv[0]) >= 0) { out[kv[0]] = decodeURIComponent(kv[1]); }
    });
    return out;
  }

  function matches(li, want) {
    if (want.subject && li.getAttribute("data-subject") !== want.subject) { return false; }
    if (want.motion && li.getAttribute("data-motion") !== want.motion) { return false; }
    if (want.tag) {
      var tags = (li.getAttribute("data-tags") || "").split(" ");
      if (tags.indexOf(want.tag) < 0) { return false; }
    }
    return true;
  }

  function apply(want) {
    var cards = document.querySelectorAll("ul.cards > li");
    var shown = [];
    for (var i = 0; i < cards.length; i++) {
      var ok = matches(cards[i], want);
      cards[i].hidden = !ok;
      if (ok) { shown.push(cards[i].getAttribute("data-id")); }
    }
    var status = document.getElementById("status");
    if (status) {
      status.textContent = shown.length + " of " + cards.length + " entries shown";
    }
    document.body.setAttribute("data-shown", shown.join(" "));
    document.body.setAttribute("data-shown-count", String(shown.length));
  }

  function current() {
    var want = {};
    KEYS.forEach(function (k) {
      var sel = document.getElementById("f-" + k);
      if (sel && sel.value) { want[k] = sel.value; }
    });
    return want;
  }

  function toHash(want) {
    var parts = [];
    KEYS.forEach(function (k) { if (want[k]) { parts.push(k + "=" + encodeURIComponent(want[k])); } });
    return parts.length ? "#" + parts.join("&") : window.location.pathname + window.location.search;
  }

  function setup() {
    var form = document.querySelector("form.filters");
    if (!form) { return; }
    var want = readHash();
    KEYS.forEach(function (k) {
      var sel = document.getElementById("f-" + k);
      if (!sel) { return; }
      if (want[k]) {
        var known = Array.prototype.some.call(sel.options, function (o) { return o.value === want[k]; });
        if (known) { sel.value = want[k]; } else { delete want[k]; }
      }
      sel.addEventListener("change", function () {
        var w = current();
        try { history.replaceState(null, "", toHash(w)); } catch (e) { /* file:// in some browsers */ }
        apply(w);
      });
    });
    form.addEventListener("reset", function () {
      setTimeout(function () {
        try { history.replaceState(null, "", toHash({})); } catch (e) { /* ignore */ }
        apply({});
      }, 0);
    });
    form.addEventListener("submit", function (ev) { ev.preventDefault(); });
    window.addEventListener("hashchange", function () {
      var w = readHash();
      KEYS.forEach(function (k) {
        var sel = document.getElementById("f-" + k);
        if (sel) { sel.value = w[k] || ""; }
      });
      apply(current());
    });
    apply(want);
  }

  setup();
  if (document.readyState === "complete") { markImages(); }
  else { window.addEventListener("load", markImages); }
})();
