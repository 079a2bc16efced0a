"""The batch's results: results.json, results.csv and the ranking table."""

import csv
import io
import json
import math
from pathlib import Path

from cable_sim.io.jsonio import dumps, write_atomic
from cable_sim.io.text import percent


def override_keys(jobs):
    """Every overridden key, in order of first appearance."""
    keys = {}
    for j in jobs:
        for k, _ in j.spec.overrides:
            keys.setdefault(k, None)
    return list(keys)


def _value(job, key):
    """The key's value in the run's resolved scene (the override if it did not resolve)."""
    section, name = key.split(".", 1)
    if job.scene is None:
        return dict(job.spec.overrides).get(key)
    return getattr(getattr(job.scene, section), name)


def _methods(records):
    out = {}
    for rec in records:
        for point in rec.get("life_repeats", {}).values():
            for method in point:
                out.setdefault(method, None)
    return list(out)


def _num(x):
    """A JSON life value ("inf" strings, None for nan) as a float."""
    if x is None:
        return math.nan
    return float(x)


def run_entries(m, jobs, records):
    """One dict a run (results.json): identity, values of the keys, life, status."""
    keys = override_keys(jobs)
    axes = [a.name for a in m.axes if a.grouped]
    entries = []
    for job, rec in zip(jobs, records):
        meta = rec["batch"]
        err = rec.get("error_estimate", {})
        labels = dict(job.spec.labels)
        crit = rec.get("critical_point")
        entries.append({
            "name": job.spec.name, "run_id": job.run_id, "status": meta["status"],
            "error": meta["error"],
            "labels": {a: labels.get(a) for a in axes},
            "values": {k: _value(job, k) for k in keys},
            "trajectory": job.spec.trajectory,
            "critical_point": crit,
            "critical_life_repeats": rec["life_repeats"][crit] if crit else None,
            "life_repeats": rec.get("life_repeats"),
            "damage_rate_per_s": rec.get("damage_rate_per_s"),
            "run_time_s": meta["wall_time_s"],
            "error_life_rel": err.get("life_rel"),
            "error_critical_life_rel": err.get("critical_life_rel"),
            "error_tip_position_norm_m": err.get("tip_position_norm_m"),
            "peak_strain": (rec.get("peak_strain") or {}).get("value"),
            "warnings": list(rec.get("warnings") or []),
            "summary": str(Path("runs") / job.run_id / "summary.json"),
        })
    return entries


def ranking(entries, method):
    """Names of the ok runs, longest critical-point life (``method``) first."""
    ok = [e for e in entries if e["status"] == "ok" and e["critical_life_repeats"]]

    def key(e):
        life = _num(e["critical_life_repeats"].get(method))
        return (math.isnan(life), 0.0 if math.isnan(life) else -life, e["name"])
    return [e["name"] for e in sorted(ok, key=key)]


def _cell(v):
    if v is None:
        return ""
    if isinstance(v, (list, dict)):
        return json.dumps(v)
    return str(v)


def results_csv(entries, methods, keys, axes):
    """``results.csv``: one row per run and point (one row for a failed run)."""
    head = (["name", "run_id"] + axes + keys + ["trajectory", "point", "critical_point"]
            + [f"life_{mth}" for mth in methods]
            + [f"damage_rate_{mth}_per_s" for mth in methods]
            + ["run_time_s", "error_critical_life_rel", "error_life_rel",
               "error_tip_position_norm_m", "peak_strain", "status", "error", "warnings"])
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(head)
    for e in entries:
        points = list(e["life_repeats"] or {}) or [None]
        for p in points:
            life = (e["life_repeats"] or {}).get(p, {})
            rate = (e["damage_rate_per_s"] or {}).get(p, {})
            row = ([e["name"], e["run_id"]] + [e["labels"][a] for a in axes]
                   + [e["values"][k] for k in keys]
                   + [e["trajectory"], p, e["critical_point"]]
                   + [life.get(mth) for mth in methods] + [rate.get(mth) for mth in methods]
                   + [e["run_time_s"], e["error_critical_life_rel"], e["error_life_rel"],
                      e["error_tip_position_norm_m"], e["peak_strain"], e["status"], e["error"],
                      "; ".join(e["warnings"])])
            w.writerow([_cell(v) for v in row])
    return buf.getvalue()


def build_results(m, jobs, records):
    """results.json's content and results.csv's text from the finished runs."""
    entries = run_entries(m, jobs, records)
    methods = _methods(records)
    keys = override_keys(jobs)
    axes = [a.name for a in m.axes if a.grouped]
    grouped = sorted({k for a in m.axes if a.grouped for g in a.values for k, _ in g})
    res = {"manifest": str(m.path), "scene": str(m.scene), "description": m.description,
           "methods": methods, "keys": keys, "axes": axes, "grouped_keys": grouped,
           "ranked_by": methods[0] if methods else None,
           "ranking": ranking(entries, methods[0]) if methods else [],
           "counts": {"runs": len(entries),
                      "ok": sum(e["status"] == "ok" for e in entries),
                      "failed": sum(e["status"] != "ok" for e in entries)},
           "runs": entries}
    return res, results_csv(entries, methods, keys, axes)


def write_results(out, m, jobs, records):
    """Write results.json and results.csv (only runs with a record); returns the results."""
    done = [(j, r) for j, r in zip(jobs, records) if r is not None]
    res, text = build_results(m, [j for j, _ in done], [r for _, r in done])
    write_atomic(Path(out) / "results.json", dumps(res, indent=2) + "\n")
    write_atomic(Path(out) / "results.csv", text)
    return res


def _fmt(v):
    if isinstance(v, float):
        return f"{v:.4g}"
    return _cell(v)


def _short(warning, peak_strain):
    """A warning as the ranking's note: its head (the clause before the first colon); the
    small-strain one as the strain it names."""
    if warning.startswith("peak strain") and peak_strain is not None:
        return f"strain {peak_strain:.3g}: beyond small strain"
    return warning.split(":")[0]


def format_ranking(res, limit=10):
    """Best and worst designs by the critical point's life (first method), as a table."""
    entries = {e["name"]: e for e in res["runs"]}
    method = res["ranked_by"]
    order = res["ranking"]
    ranked = [entries[n] for n in order]
    varying = [k for k in res["keys"] if k not in res["grouped_keys"]
               and len({_cell(e["values"][k]) for e in ranked}) > 1]
    cols = res["axes"] + varying
    if len({e["trajectory"] for e in ranked}) > 1:
        cols.append("trajectory")
    lines = []
    if order:
        lines.append(f"Designs by the life of their critical point ({method}, repeats of the "
                     "motion cycle), best first:")
        head = (["rank", "run"] + cols
                + ["critical point", f"life ({method})", "error est.", "run_id", "note"])
        rows = []
        shown = (list(enumerate(order)) if len(order) <= limit else
                 list(enumerate(order))[: limit // 2] + [None]
                 + list(enumerate(order))[-(limit // 2):])
        for item in shown:
            if item is None:
                rows.append(["..."] + [""] * (len(head) - 1))
                continue
            rank, name = item
            e = entries[name]
            vals = [e["labels"].get(c) if c in res["axes"] else
                    e["trajectory"] if c == "trajectory" else e["values"][c] for c in cols]
            life = _num(e["critical_life_repeats"][method])
            rel = e.get("error_critical_life_rel")
            est = "" if rel is None else percent(rel)
            note = "; ".join(_short(w, e["peak_strain"]) for w in e["warnings"])
            rows.append([str(rank + 1), name] + [_fmt(v) for v in vals]
                        + [e["critical_point"], f"{life:.4g}", est, e["run_id"], note])
        if not any(r[-1] for r in rows):            # no run has a note: no column
            head, rows = head[:-1], [r[:-1] for r in rows]
        widths = [max(len(r[i]) for r in rows + [head]) for i in range(len(head))]
        for r in [head] + rows:
            lines.append("  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    failed = [e for e in res["runs"] if e["status"] != "ok"]
    if failed:
        lines.append(f"Failed runs ({len(failed)}):")
        lines += [f"  {e['name']} ({e['run_id']}): {e['error']}" for e in failed]
    return "\n".join(lines)
