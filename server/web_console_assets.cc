#include "server/web_console_assets.h"

#include "absl/strings/str_cat.h"

namespace binpick::server {

const char kWebConsoleCss[] = R"css(
body { font: 14px/1.4 system-ui, sans-serif; margin: 0; color: #1b1f24; background: #f4f5f7; }
header { background: #1f3a5f; color: #fff; padding: 8px 16px; display: flex; gap: 16px; align-items: baseline; }
header a { color: #cfe0ff; }
header h1 { font-size: 18px; margin: 0; }
main { padding: 12px 16px; }
#status { margin-left: auto; font-size: 12px; opacity: .85; }
table { border-collapse: collapse; background: #fff; margin: 6px 0 12px; }
th, td { border: 1px solid #d5d8dd; padding: 3px 8px; text-align: left; vertical-align: top; }
th { background: #eef0f3; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.ok { color: #17692f; } .bad { color: #a3221b; } .muted { color: #6b7280; }
.pick { background: #fff; border: 1px solid #d5d8dd; border-radius: 6px; padding: 10px; margin: 0 0 14px;
        display: flex; gap: 14px; flex-wrap: wrap; }
.pick img { max-width: 640px; width: 100%; border: 1px solid #d5d8dd; image-rendering: auto; }
.pick h3 { margin: 0 0 6px; font-size: 15px; }
tr.taken td { background: #e3f5e8; font-weight: 600; }
details { margin: 2px 0; } summary { cursor: pointer; }
.panel { background: #fff; border: 1px solid #d5d8dd; border-radius: 6px; padding: 8px 12px; margin-bottom: 12px; }
form input { font: inherit; padding: 4px; width: 28em; }
)css";

const char kWebConsoleJs[] = R"js(
(function () {
  'use strict';
  var REFRESH_MS = 3000;
  function el(tag, attrs, children) {
    var e = document.createElement(tag);
    Object.keys(attrs || {}).forEach(function (k) { e.setAttribute(k, attrs[k]); });
    (children || []).forEach(function (c) {
      e.appendChild(typeof c === 'string' || typeof c === 'number' ? document.createTextNode(String(c)) : c);
    });
    return e;
  }
  function num(v, digits) { return (typeof v === 'number') ? v.toFixed(digits) : '-'; }
  function age(seconds) {
    if (!(seconds >= 0)) return '-';
    if (seconds < 90) return seconds.toFixed(0) + ' s';
    if (seconds < 5400) return (seconds / 60).toFixed(0) + ' min';
    if (seconds < 172800) return (seconds / 3600).toFixed(1) + ' h';
    return (seconds / 86400).toFixed(1) + ' d';
  }
  function ago(time_us, now_us) { return time_us > 0 ? age((now_us - time_us) / 1e6) + ' ago' : 'never'; }
  function rate(s, a) { return a > 0 ? (100 * s / a).toFixed(1) + ' % (' + s + '/' + a + ')' : 'no outcomes'; }
  function table(headers, rows, rowClass) {
    var t = el('table', {}, [el('tr', {}, headers.map(function (h) { return el('th', {}, [h]); }))]);
    rows.forEach(function (r, i) {
      t.appendChild(el('tr', rowClass ? { 'class': rowClass(i) } : {}, r.map(function (c) {
        return el('td', typeof c === 'number' ? { 'class': 'num' } : {}, [c]);
      })));
    });
    return t;
  }
  function replace(id, node) { var old = document.getElementById(id); old.replaceChildren(node); }
  function health(s) {
    return el('div', { 'class': 'panel', id: 'health' }, ['server: up ' + age(s.uptime_s) + ', ' + s.requests +
      ' RPCs, ' + s.in_flight + ' in flight, schema v' + s.schema_version + ', recording ' +
      (s.record_picks_per_cell > 0 ? 'last ' + s.record_picks_per_cell + ' picks per cell' : 'off')]);
  }
  function calibrationText(list) {
    if (!list.length) return 'none active';
    return list.map(function (c) { return c.kind.replace('CALIBRATION_KIND_', '') + ' ' + age(c.age_s) + ' old'; })
      .join(', ');
  }
  function driftNode(d) {
    if (!d) return el('span', { 'class': 'muted drift' }, ['no record']);
    return el('span', { 'class': (d.verdict === 'OK' ? 'ok' : 'bad') + ' drift' }, [d.verdict + ': ' +
      d.max_displacement_mm.toFixed(2) + ' mm, ' + d.rotation_deg.toFixed(3) + ' deg, checked ' + age(d.age_s) +
      ' ago']);
  }
  function renderOverview(d) {
    replace('health-slot', health(d.server));
    var rows = d.cells.map(function (c) {
      var link = el('a', { href: '/' + c.name, 'class': 'cell-link' }, [c.name]);
      return [link, c.display_name, ago(c.last_pick_us, d.server.time_us), c.last_status || '-', c.plan_picks,
        rate(c.last_hour.successes, c.last_hour.attempts), calibrationText(c.calibrations),
        driftNode(c.drift), c.recorded ? 'yes' : 'no'];
    });
    replace('cells', table(['cell', 'name', 'last pick', 'last status', 'PlanPicks', 'success (last hour)',
      'calibration', 'drift', 'recorded'], rows));
  }
  function statsPlot(rows) {
    var NS = 'http://www.w3.org/2000/svg', rowH = 18, w = 420;
    var svg = document.createElementNS(NS, 'svg');
    svg.setAttribute('width', w);
    svg.setAttribute('height', rowH * rows.length + 4);
    svg.setAttribute('id', 'stats-plot');
    rows.forEach(function (r, i) {
      var frac = r.attempts > 0 ? r.successes / r.attempts : 0;
      var bg = document.createElementNS(NS, 'rect');
      [['x', 200], ['y', i * rowH + 2], ['width', 200], ['height', rowH - 4], ['fill', '#e5e7eb']].forEach(
        function (a) { bg.setAttribute(a[0], a[1]); });
      var bar = document.createElementNS(NS, 'rect');
      [['x', 200], ['y', i * rowH + 2], ['width', 200 * frac], ['height', rowH - 4], ['fill', '#2f855a']].forEach(
        function (a) { bar.setAttribute(a[0], a[1]); });
      var label = document.createElementNS(NS, 'text');
      label.setAttribute('x', 0); label.setAttribute('y', i * rowH + 14); label.setAttribute('font-size', 12);
      label.textContent = r.grasp_point + ' ' + (100 * frac).toFixed(0) + ' %';
      svg.appendChild(bg); svg.appendChild(bar); svg.appendChild(label);
    });
    return svg;
  }
  function renderStats(stats) {
    var rows = stats.grasp_points.map(function (g) {
      return [g.part, g.grasp_point, g.attempts, g.successes, rate(g.successes, g.attempts)];
    });
    var box = el('div', {}, [table(['part', 'grasp point', 'attempts', 'successes', 'success rate'], rows)]);
    if (rows.length) box.appendChild(statsPlot(stats.grasp_points));
    replace('stats', box);
  }
  function rejectionGroups(p) {
    return el('div', { 'class': 'rejections' }, p.rejections.map(function (g) {
      var items = g.items.map(function (r) {
        return el('li', {}, ['detection ' + r.detection_id + (r.grasp_point ? ', ' + r.grasp_point : '') + ': ' +
          r.message]);
      });
      if (g.count > g.items.length) {
        items.push(el('li', { 'class': 'muted' }, ['and ' + (g.count - g.items.length) + ' more']));
      }
      return el('details', {}, [el('summary', { 'class': 'reason' }, [g.reason.replace('REJECTION_REASON_', '') +
        ' x ' + g.count]), el('ul', {}, items)]);
    }));
  }
  function outcomeText(p) {
    if (!p.outcome) return 'no outcome reported';
    var o = p.outcome;
    return 'taken: ' + o.grasp_point + ' (rank ' + o.grasp_rank + '): ' + (o.success ? 'success' : 'FAILED' +
      (o.reason ? ' (' + o.reason + ')' : ''));
  }
  function pickCard(cell, p, now_us) {
    var taken = p.outcome ? p.outcome.grasp_rank : 0;
    var src = '/' + cell + '/picks/' + p.id + '.png';
    var left = p.has_picture ? el('img', { src: src, alt: 'debug picture of pick ' + p.id, 'class': 'debug-picture' })
                             : el('p', { 'class': 'muted' }, ['no picture']);
    var right = el('div', {}, [
      el('h3', {}, ['pick ' + p.id + ' - ' + ago(p.time_us, now_us) + ' - ' + p.status.replace('PICK_STATUS_', '') +
        ' - ' + p.input + ', ' + num(p.latency_s * 1000, 0) + ' ms']),
      el('p', { 'class': (p.outcome ? (p.outcome.success ? 'ok' : 'bad') : 'muted') + ' outcome' }, [outcomeText(p)]),
      table(['detection', 'score', 'inliers', 'p-value'], p.detections.map(function (d) {
        return [d.id, num(d.score, 3), num(d.inlier_fraction, 2), d.p_value.toExponential(1)];
      })),
      table(['rank', 'detection', 'grasp point', 'score', 'tilt deg', 'clearance mm', 'X_WT mm'],
        p.grasps.map(function (g) {
          return [g.rank, g.detection_id, g.grasp_point, num(g.score, 3), num(g.tilt_deg, 1), num(g.clearance_mm, 1),
            g.position_mm.map(function (v) { return v.toFixed(1); }).join(', ')];
        }), function (i) { return p.grasps[i].rank === taken ? 'taken grasp' : 'grasp'; }),
      el('p', {}, [p.rejection_count + ' rejected, by reason:']), rejectionGroups(p)]);
    return el('div', { 'class': 'pick', id: 'pick-' + p.id }, [left, right]);
  }
  var lastPicksKey = null;
  function renderCell(d) {
    replace('health-slot', health(d.server));
    var c = d.cell;
    replace('summary', el('div', { 'class': 'panel' }, [c.name + (c.display_name ? ' (' + c.display_name + ')' : '') +
      ': last pick ' + ago(c.last_pick_us, d.server.time_us) + ', success ' +
      rate(c.last_hour.successes, c.last_hour.attempts) + ' in the last hour; calibration ' +
      calibrationText(c.calibrations) + '; drift ',
      driftNode(c.drift), c.recorded ? '' : '; picks are not recorded for this cell (binpickd --record-picks-per-cell)']));
    renderStats(d.stats);
    var key = JSON.stringify(d.picks.map(function (p) { return [p.id, p.outcome]; }));
    if (key === lastPicksKey) return;
    lastPicksKey = key;
    var box = el('div', {}, d.picks.map(function (p) { return pickCard(c.name, p, d.server.time_us); }));
    if (!d.picks.length) box.appendChild(el('p', { 'class': 'muted' }, ['no recorded picks yet']));
    replace('picks', box);
  }
  function refresh() {
    var page = document.body.getAttribute('data-page');
    var url = page === 'cell' ? '/api/' + document.body.getAttribute('data-cell') : '/api/overview';
    fetch(url, { credentials: 'same-origin', cache: 'no-store' }).then(function (r) {
      if (!r.ok) return r.text().then(function (t) { throw new Error(r.status + ' ' + t); });
      return r.json();
    }).then(function (d) {
      if (page === 'cell') renderCell(d); else renderOverview(d);
      replace('status', document.createTextNode('updated ' + new Date().toLocaleTimeString()));
    }).catch(function (e) { replace('status', document.createTextNode('update failed: ' + e.message)); });
  }
  document.addEventListener('DOMContentLoaded', function () {
    var page = document.body.getAttribute('data-page');
    if (page !== 'cell' && page !== 'overview') return;
    refresh();
    setInterval(refresh, REFRESH_MS);
  });
})();
)js";

std::string HtmlEscape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&#39;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::string Page(const std::string& title, const std::string& body_attrs, const std::string& main) {
  return absl::StrCat("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>", HtmlEscape(title),
                      "</title><link rel=\"stylesheet\" href=\"/assets/app.css\">"
                      "<script src=\"/assets/app.js\"></script></head><body ", body_attrs,
                      "><header><h1>binpick</h1><a href=\"/\">cells</a><a href=\"/logout\">sign out</a>"
                      "<span id=\"status\"></span></header><main>", main, "</main></body></html>\n");
}

}  // namespace

std::string OverviewHtml() {
  return Page("binpick cells", "data-page=\"overview\"",
              "<div id=\"health-slot\"></div><h2>Cells</h2><div id=\"cells\">loading...</div>");
}

std::string CellHtml(const std::string& cell) {
  return Page("binpick " + cell, absl::StrCat("data-page=\"cell\" data-cell=\"", HtmlEscape(cell), "\""),
              absl::StrCat("<div id=\"health-slot\"></div><h2>", HtmlEscape(cell),
                           "</h2><div id=\"summary\"></div><h2>Success per grasp point</h2><div id=\"stats\"></div>"
                           "<h2>Last picks</h2><div id=\"picks\">loading...</div>"));
}

std::string LoginHtml(const std::string& message) {
  return absl::StrCat("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>binpick sign in"
                      "</title><link rel=\"stylesheet\" href=\"/assets/app.css\"></head><body><header><h1>binpick"
                      "</h1></header><main><p>", HtmlEscape(message),
                      "</p><form method=\"get\" action=\"/login\"><label>Token (admin or cell) "
                      "<input type=\"password\" name=\"token\" autocomplete=\"off\"></label> "
                      "<button type=\"submit\">Sign in</button></form></main></body></html>\n");
}

std::string ErrorHtml(int code, const std::string& message) {
  return Page(absl::StrCat("binpick ", code), "data-page=\"error\"",
              absl::StrCat("<h2>", code, "</h2><p id=\"error\">", HtmlEscape(message),
                           "</p><p><a href=\"/\">overview</a></p>"));
}

}  // namespace binpick::server
