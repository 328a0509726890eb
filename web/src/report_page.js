// The demo report's page, rendered in the browser from the run's summary.
// A plain classic script (no imports, no bundling), so the page's tables and
// pictures show even where the 3D viewer bundle was not built; apps/ compiles
// this file into aeroscan and writes it as report/report_page.js.
//
// Input: window.AEROSCAN_REPORT, set by report_data.js: the object of
// report/summary.json (schema_version 1; see apps/demo_report.h).
// Output: the page under <main id="report">. When summary.viewer.available,
// it then loads summary.viewer.scripts in order (viewer_data.js, each
// strategy's textured model, report_viewer.js), which draw into #viewer.
(function () {
  'use strict';

  // Numbers as the report prints them; JSON's null (a NaN or an infinity
  // the run could not measure) shows as a dash.
  function Fixed(v, digits) {
    return typeof v === 'number' && isFinite(v) ? v.toFixed(digits) : '–';
  }

  // An element with attributes and children (strings become text nodes, so
  // nothing from the summary is ever parsed as HTML).
  function El(tag, attributes, children) {
    const e = document.createElement(tag);
    for (const [k, v] of Object.entries(attributes || {})) {
      if (v !== null && v !== undefined) e.setAttribute(k, v);
    }
    for (const c of [].concat(children || [])) {
      if (c !== null && c !== undefined) e.append(c instanceof Node ? c : String(c));
    }
    return e;
  }

  function Bold(text) { return El('b', {}, text); }
  function Failed(text) { return El('span', { class: 'failed' }, text); }
  function Swatch(color) { return El('span', { class: 'swatch', style: 'background:' + color }); }

  // The metrics entry of `s` whose τ is nearest `tau`; null when it has none.
  function NearestMetric(s, tau) {
    let best = null;
    for (const m of s.metrics) {
      if (!best || Math.abs(m.tau_m - tau) < Math.abs(best.tau_m - tau)) best = m;
    }
    return best;
  }

  function MetricAt(s, tau) {
    return s.metrics.find((m) => m.tau_m === tau) || null;
  }

  // Every τ any strategy was scored at, ascending.
  function AllTaus(strategies) {
    const taus = new Set();
    for (const s of strategies) for (const m of s.metrics) taus.add(m.tau_m);
    return Array.from(taus).sort((a, b) => a - b);
  }

  function TotalSeconds(timings) {
    return timings.reduce((sum, t) => sum + t.seconds, 0);
  }

  function Header(r) {
    document.title = 'aeroscan demo report: ' + r.scene;
    return [
      El('h1', {}, 'aeroscan demo: ' + r.scene),
      El('p', { class: 'meta' }, ['Command: ', El('code', {}, r.command), El('br'), 'Machine: ' + r.machine]),
      El('p', {}, ['The planned flight (', Bold('optimized'),
                   ') against the baselines at the same flight budget: each was flown in ' +
                   'simulation, reconstructed and evaluated against the true scene.']),
    ];
  }

  // Who has the best F-score at the headline τ, and every strategy's.
  function Headline(r) {
    const box = El('div', { class: 'headline', id: 'headline' });
    const best = r.best_at_headline_tau;
    box.append('At τ = ' + Fixed(r.headline_tau_m, 2) + ' m, ');
    if (best.length === 0) {
      box.append('no strategy has a score.');
      return box;
    }
    best.forEach((name, i) => {
      if (i) box.append(i + 1 === best.length ? ' and ' : ', ');
      box.append(Bold(name));
    });
    box.append(best.length === 1 ? ' has the best F-score:' : ' tie for the best F-score:');
    r.strategies.forEach((s, i) => {
      box.append(' ' + s.name + ' ');
      const m = NearestMetric(s, r.headline_tau_m);
      if (s.status !== 'ok') box.append(Failed('failed'));
      else box.append(m ? Fixed(m.fscore, 3) : 'no score');
      box.append(i + 1 === r.strategies.length ? '.' : ',');
    });
    return box;
  }

  function Cell(text, extra) {
    return El('td', { class: 'num' + (extra ? ' ' + extra : '') }, text);
  }

  // The strategies side by side: a row per figure, a column per strategy.
  function ComparisonTable(r) {
    const strategies = r.strategies;
    const table = El('table', { id: 'comparison' });
    table.append(El('tr', {}, [El('th')].concat(strategies.map((s) =>
      El('th', { class: 'num' }, [Swatch(s.color), s.name])))));
    const row = (label, cell) => table.append(El('tr', {}, [El('td', {}, label)].concat(strategies.map(cell))));

    row('status', (s) => (s.status === 'ok' ? Cell('ok') : Cell('failed', 'failed')));
    row('clearance from the true scene (m)', (s) => {
      if (s.true_clearance_m === null) return Cell('—');
      const v = Fixed(s.true_clearance_m, 2) + ' of ' + Fixed(s.margin_m, 1);
      if (s.truth_violations.length === 0) {
        return Cell(v + (s.true_clearance_m >= s.margin_m ? ' (≥ margin)' : ''));
      }
      return Cell(v + ': UNSAFE, ' + s.truth_violations.length + ' violation(s)', 'failed');
    });
    row('planned against', (s) => Cell(s.checked_against || '—'));
    row('flight budget (s)', (s) => Cell(Fixed(s.budget_s, 0)));
    row('budget used (s)', (s) => Cell(Fixed(s.budget_used_s, 0) +
        (s.budget_s > 0 ? ' (' + Fixed(100 * s.budget_used_s / s.budget_s, 0) + ' %)' : '')));
    row('path length (m)', (s) => Cell(Fixed(s.path_length_m, 0)));
    row('photos', (s) => Cell(String(s.photos)));
    row('coverage f (m²)', (s) => Cell(Fixed(s.coverage_m2, 1)));
    row('coverage, share of reachable', (s) => Cell(Fixed(100 * s.coverage_fraction, 1) + ' %'));
    row('predicted recall (coarse mesh)', (s) => Cell(s.predicted_recall === null ? '—' : Fixed(s.predicted_recall, 3)));

    // Precision, recall and F-score at every τ; the best F at each is marked.
    for (const tau of AllTaus(strategies)) {
      let best = -1;
      for (const s of strategies) {
        const m = MetricAt(s, tau);
        if (s.status === 'ok' && m) best = Math.max(best, m.fscore);
      }
      for (const [label, key] of [['precision', 'precision'], ['recall', 'recall'], ['F-score', 'fscore']]) {
        row(label + ' @ τ = ' + Fixed(tau, 2) + ' m', (s) => {
          const m = MetricAt(s, tau);
          if (!m) return Cell('–');
          const mark = key === 'fscore' && s.status === 'ok' && m.fscore === best;
          return Cell(Fixed(m[key], 3), mark ? 'best' : '');
        });
      }
    }

    // demo --colmap-poses: registration and F from the photos alone.
    if (strategies.some((s) => s.colmap_poses)) {
      row([Bold('from photos alone (COLMAP poses, EXIF GPS):'), ' registered'], (s) => {
        const c = s.colmap_poses;
        if (!c) return Cell('—');
        let v = c.registered + ' of ' + c.photos;
        if (c.camera_rms_to_gps_m !== null) v += ', ' + Fixed(c.camera_rms_to_gps_m, 3) + ' m RMS to GPS';
        return c.failure ? Cell(v + ': ' + c.failure, 'failed') : Cell(v);
      });
      for (const tau of AllTaus(strategies)) {
        row('F-score @ τ = ' + Fixed(tau, 2) + ' m, COLMAP poses', (s) => {
          const m = s.colmap_poses && s.colmap_poses.metrics.find((x) => x.tau_m === tau);
          return Cell(m ? Fixed(m.fscore, 3) : '–');
        });
      }
    }

    // Every stage any strategy timed, in first-seen order, and the totals.
    const stages = [];
    for (const s of strategies) for (const t of s.timings) if (!stages.includes(t.stage)) stages.push(t.stage);
    for (const stage of stages) {
      row(stage + ' (s)', (s) => {
        const t = s.timings.find((x) => x.stage === stage);
        return Cell(t ? Fixed(t.seconds, 1) : '–');
      });
    }
    row(Bold('stages total (s)'), (s) => Cell(Fixed(TotalSeconds(s.timings), 1)));
    return [El('h2', {}, 'Strategies side by side'), table];
  }

  function TimingTable(timings, id) {
    const table = El('table', { id }, El('tr', {}, [El('th', {}, 'stage'), El('th', { class: 'num' }, 'seconds')]));
    for (const t of timings) table.append(El('tr', {}, [El('td', {}, t.stage), Cell(Fixed(t.seconds, 1))]));
    table.append(El('tr', { class: 'total' }, [El('td', {}, 'total'), Cell(Fixed(TotalSeconds(timings), 1))]));
    return table;
  }

  function Picture(file, alt, note) {
    if (!file) return El('div', { class: 'missing' }, note || 'No picture');
    return El('a', { href: file }, El('img', { src: file, alt }));
  }

  // Pictures: a row per kind, a column per strategy.
  function Pictures(r) {
    const strategies = r.strategies;
    const columns = 'grid-template-columns:repeat(' + strategies.length + ',1fr)';
    let largest_tau = 0;
    for (const s of strategies) for (const m of s.metrics) largest_tau = Math.max(largest_tau, m.tau_m);
    const out = [El('h2', {}, 'Pictures')];
    const kinds = [
      ['top', 'plan', 'Tour from above', 'pictures-top',
       'Path from home (blue dot) and back, with a frustum per photo; the same view for every strategy.'],
      ['oblique', 'plan', 'Tour, oblique', 'pictures-oblique', null],
      ['coverage', 'coverage', 'Coverage on the coarse mesh', 'pictures-coverage',
       'The planner\'s coverage.ply: red where no viewing direction is covered, through yellow, ' +
       'to green where half of them or more are.'],
      ['error', 'error', 'Reconstruction coloured by error', 'pictures-error',
       ['Distance of each reconstructed point to the true surface (grey: true surface with no point ' +
        'on it): ', El('span', { class: 'legend' }), ' 0 to ' + Fixed(largest_tau, 2) +
        ' m and beyond; the same view for every strategy.']],
    ];
    for (const [kind, note_kind, title, id, caption] of kinds) {
      out.push(El('h3', {}, title));
      if (caption) out.push(El('p', { class: 'meta' }, caption));
      out.push(El('div', { class: 'grid', id, style: columns }, strategies.map((s) =>
        El('div', {}, [El('div', { class: 'label' }, s.name),
                       Picture(s.pictures[kind], s.name + ' ' + title, s.picture_notes[note_kind])]))));
    }
    return out;
  }

  // Per strategy: its own tables and the files users open in their tools.
  function StrategyCard(s) {
    const card = El('div', { class: 'card', id: 'strategy-' + s.name.replace(/[^A-Za-z0-9_-]/g, '_') },
                    El('h3', {}, [Swatch(s.color), s.name]));
    if (s.failure) card.append(El('p', { class: 'failed' }, 'Failed: ' + s.failure));
    for (const v of s.truth_violations) {
      card.append(El('p', { class: 'failed' }, 'Unsafe against the true scene: ' + v));
    }
    card.append(El('table', {}, [
      El('tr', {}, [El('td', {}, 'budget used'), Cell(Fixed(s.budget_used_s, 0) + ' of ' + Fixed(s.budget_s, 0) + ' s')]),
      El('tr', {}, [El('td', {}, 'photos'), Cell(String(s.photos))]),
      El('tr', {}, [El('td', {}, 'path length'), Cell(Fixed(s.path_length_m, 0) + ' m')]),
      El('tr', {}, [El('td', {}, 'coverage f'), Cell(Fixed(s.coverage_m2, 1) + ' m² (' +
                                                     Fixed(100 * s.coverage_fraction, 1) + ' % of reachable)')]),
    ]));
    if (s.metrics.length) {
      const scores = El('table', {}, El('tr', {}, ['τ (m)', 'precision', 'recall', 'F-score'].map((h) =>
        El('th', { class: 'num' }, h))));
      for (const m of s.metrics) {
        scores.append(El('tr', {}, [Cell(Fixed(m.tau_m, 2)), Cell(Fixed(m.precision, 3)),
                                    Cell(Fixed(m.recall, 3)), Cell(Fixed(m.fscore, 3))]));
      }
      card.append(scores);
    } else {
      card.append(El('p', { class: 'missing' }, 'No evaluation.'));
    }
    if (s.timings.length) card.append(TimingTable(s.timings));
    const outputs = Object.entries(s.outputs);
    if (outputs.length) {
      const p = El('p', { class: 'outputs' }, 'Open in your own tools:');
      for (const [label, path] of outputs) p.append(' ', El('a', { href: '../' + path }, label));
      card.append(p);
    }
    return card;
  }

  // The 3D viewer's place, or one line saying why there is none.
  function Viewer(r) {
    const out = [El('h2', {}, '3D viewer')];
    if (r.viewer.available) {
      out.push(El('div', { id: 'viewer-toggles' }, [
        El('button', { id: 'viewer-reset', type: 'button' }, 'Reset view'),
        El('span', { id: 'viewer-surfaces' }, 'Surface:'), ' Tours and frustums:']));
      out.push(El('div', { id: 'viewer' }));
      out.push(El('p', { id: 'viewer-status', 'data-state': 'loading' }, '3D viewer loading…'));
    } else {
      out.push(El('p', { id: 'viewer-status', 'data-state': 'unavailable' }, r.viewer.note || '3D viewer unavailable'));
    }
    return out;
  }

  // Scripts in order, each after the one before has run.
  function LoadScripts(sources) {
    if (!sources.length) return;
    const script = document.createElement('script');
    script.src = sources[0];
    script.addEventListener('load', () => LoadScripts(sources.slice(1)));
    document.body.appendChild(script);
  }

  function Render() {
    const r = window.AEROSCAN_REPORT;
    const main = document.getElementById('report');
    if (!r || r.schema_version !== 1) {
      main.append(El('p', { class: 'failed' },
                     'This report has no readable summary (report_data.js missing, or not schema 1).'));
      return;
    }
    main.append(...Header(r), Headline(r), ...ComparisonTable(r));
    if (r.shared_timings.length) {
      main.append(El('h3', {}, 'Shared stages'), TimingTable(r.shared_timings, 'shared-timings'));
    }
    main.append(...Pictures(r));
    main.append(El('h2', {}, 'Per strategy'), El('div', { class: 'cards' }, r.strategies.map(StrategyCard)));
    main.append(...Viewer(r));
    main.append(El('p', { class: 'meta' }, ['Figures for programs: ', El('a', { href: 'summary.json' }, 'summary.json'), '.']));
    main.dataset.state = 'rendered';
    if (r.viewer.available) LoadScripts(r.viewer.scripts);
  }

  Render();
})();
