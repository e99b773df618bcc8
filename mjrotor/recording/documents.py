"""Static documents of a recording: the airframe YAML, Gamma_B, the run parameters, the summary."""

from __future__ import annotations

import json
from pathlib import Path

import rerun as rr
import yaml

from ..model.airframe import Airframe
from ..model.cas import summarize
from ..util.jsonable import jsonable
from .entities import DOC_AIRFRAME, DOC_CAS, DOC_CONTROLLER, DOC_RUN, DOC_SUMMARY


def airframe_yaml(airframe: Airframe) -> str:
    """The airframe's YAML: the file's own text (comments and sources kept) when it came from a
    readable file, else the mapping it was built from."""
    path = Path(airframe.source)
    try:
        if path.is_file():
            return path.read_text(encoding="utf-8")
    except OSError:
        pass
    return yaml.safe_dump(airframe.spec, sort_keys=False) if airframe.spec else f"# {airframe.name}: no spec kept\n"


ROW_SYMBOLS = ("Fx", "Fy", "Fz", "Tφ", "Tθ", "Tψ")


def _entry(v: float) -> str:
    return "0" if v == 0 else f"{v:.4g}"


def cas_markdown(airframe: Airframe) -> str:
    """Gamma_B as a markdown table (rows Fx .. Tpsi, one column per rotor) under a one-line title
    with its rank, so that the table is what the pane shows first; the details follow it."""
    s = summarize(airframe)
    gamma = s.gamma
    spin = ["cw" if r.spin > 0 else "ccw" for r in airframe.rotors]
    header = "| | " + " | ".join(f"{i + 1} {spin[i]}" for i in range(airframe.n_rotors)) + " |"
    names = ", ".join(f"{i + 1} {r.name}" for i, r in enumerate(airframe.rotors))
    rule = "|---|" + "---:|" * gamma.shape[1]
    rows = [f"| **{ROW_SYMBOLS[k]}** | " + " | ".join(_entry(v) for v in gamma[k]) + " |" for k in range(6)]
    return "\n".join(
        [
            f"**Γ_B of {airframe.name}**: rank {s.rank}, sets {', '.join(s.controls) or 'nothing'} "
            "(N and N m per (rad/s)²)",
            "",
            header,
            rule,
            *rows,
            "",
            f"Rotors: {names}.",
            "",
            "u_B = Γ_B Ω with Ω = [ω_1² … ω_N²] (eq. 16); rows in the body frame (FLU), column i = "
            "[b a_i; b r_i × a_i + P_i d a_i].",
            "",
            "```",
            s.describe(),
            "```",
        ]
    )


def run_markdown(run_info: dict) -> str:
    text = json.dumps(jsonable(run_info), indent=2, default=str, allow_nan=False)
    return "# Run parameters\n\n```json\n" + text + "\n```\n"


def log_documents(
    rec: rr.RecordingStream,
    airframe: Airframe,
    run_info: dict | None = None,
    summary_text: str | None = None,
    controller_text: str | None = None,
) -> None:
    md = rr.MediaType.MARKDOWN
    rec.log(DOC_AIRFRAME, rr.TextDocument(airframe_yaml(airframe), media_type=rr.MediaType.TEXT), static=True)
    rec.log(DOC_CAS, rr.TextDocument(cas_markdown(airframe), media_type=md), static=True)
    rec.log(DOC_RUN, rr.TextDocument(run_markdown(run_info or {}), media_type=md), static=True)
    if summary_text:
        rec.log(DOC_SUMMARY, rr.TextDocument("```\n" + summary_text + "\n```\n", media_type=md), static=True)
    if controller_text:
        rec.log(DOC_CONTROLLER, rr.TextDocument(controller_text, media_type=rr.MediaType.TEXT), static=True)
