"""The report of an `identify` folder: report.html with the torque prediction errors, the base
parameters (their expressions, least squares with standard deviations, the consistent estimate)
and the measured against predicted torques of the first held-out run."""

from __future__ import annotations

import html
import json
from pathlib import Path

from .report import STYLE, img_tag


def _errors_table(errors: dict) -> str:
    rows = ["<tr><th>run</th><th>model</th>" + "".join(f"<th>joint {j + 1}</th>" for j in range(5)) + "</tr>"]
    for run, by_model in errors.items():
        for model, e in by_model.items():
            rows.append(f"<tr><td>{html.escape(run)}</td><td>{html.escape(model)}</td>"
                        + "".join(f"<td>{x:.2f}%</td>" for x in e) + "</tr>")
    return "<table>" + "".join(rows) + "</table>"


def _base_table(base: list) -> str:
    rows = ["<tr><th>base parameter</th><th>least squares</th><th>std</th><th>consistent</th></tr>"]
    for b in base:
        rows.append(f"<tr><td><code>{html.escape(b['expression'])}</code></td><td>{b['least_squares']:.5g}</td>"
                    f"<td>{b['std']:.2g}</td><td>{b['consistent']:.5g}</td></tr>")
    return "<table>" + "".join(rows) + "</table>"


def write_identify_report(folder) -> Path:
    """Writes folder/report.html of an identify folder (its metrics.json); returns its path."""
    folder = Path(folder)
    m = json.loads((folder / "metrics.json").read_text())
    head = "scorbot_drake identification: " + ", ".join(Path(r).name for r in m["runs"])
    figure = folder / "measured_vs_predicted.png"
    page = (f"<!DOCTYPE html><html lang=en><head><meta charset=utf-8><title>{html.escape(head)}</title>"
            f"<style>{STYLE}</style></head><body><h1>{html.escape(head)}</h1>"
            f"<p>{m['base_parameter_count']} base parameters from {m['samples']} samples (low-passed at "
            f"{m['cutoff_hz']:g} Hz); the physically consistent estimate by {html.escape(m['solver'])} in "
            f"{1e3 * m['solve_time']:.1f} ms. The model: <code>identified.urdf</code>, its scenario keys "
            "<code>identified.yaml</code>.</p>"
            "<section><h2>Torque prediction error, RMS in % of the RMS torque</h2>" + _errors_table(
                m["torque_rms_error_percent"]) + "</section>"
            + (f"<section><h2>Measured and predicted torques (held out)</h2>{img_tag(figure)}</section>"
               if figure.is_file() else "")
            + "<section><h2>Base parameters</h2>" + _base_table(m["base_parameters"]) + "</section></body></html>")
    out = folder / "report.html"
    out.write_text(page)
    return out


__all__ = ["write_identify_report"]
