"""``foonkit validate``: check plans, FOON files, domains, scenes and detections."""

from __future__ import annotations

from pathlib import Path

import typer

from ..diagnostics import Severity
from ..io.load import (
    FOON_TEXT_SUFFIXES,
    expand_paths,
    is_foreign,
    looks_like_foon_text,
    read_document,
)
from ..validate import validate_plan
from ._common import OutputFormat, print_json


def validate(
    paths: list[Path] = typer.Argument(..., help="Files or folders to check."),
    output: OutputFormat = typer.Option(OutputFormat.text, "--format", help="text or json."),
    domain: str = typer.Option(
        None,
        "--domain",
        help="Also check plans against this domain "
        "(a shipped name or a file); 'auto': the domain each plan names.",
    ),
) -> None:
    """Check files; exit 0 when no errors (warnings allowed), 1 on errors, 2 when a file
    cannot be read or parsed at all."""
    domains: dict[str, object] = {}

    def domain_for(plan):
        name = plan.metadata.domain if domain == "auto" else domain
        if not name:
            return None
        if name not in domains:
            from ..domains import load_domain

            domains[name] = load_domain(name)
        return domains[name]

    if domain and domain != "auto":
        domain_for(None)  # an unknown domain fails before any file is read
    results, skipped = [], []
    for path, in_folder in expand_paths(paths):
        if (
            in_folder
            and path.suffix.lower() in FOON_TEXT_SUFFIXES
            and not looks_like_foon_text(path)
        ):
            skipped.append(str(path))
            continue
        doc = read_document(path)
        if in_folder and is_foreign(doc):
            skipped.append(str(path))
            continue
        diagnostics = list(doc.diagnostics)
        if doc.plan is not None:
            diagnostics += validate_plan(doc.plan, path=str(path), domain=domain_for(doc.plan))
        results.append((doc, diagnostics))
    unreadable = any(doc.unreadable for doc, _ in results)
    errors = sum(d.is_error for _, ds in results for d in ds)
    warnings = sum(d.severity is Severity.WARNING for _, ds in results for d in ds)
    if output is OutputFormat.json:
        print_json(
            {
                "files": [
                    {
                        "path": doc.path,
                        "kind": doc.kind,
                        "valid": not any(d.is_error for d in ds),
                        "diagnostics": [d.to_json() for d in ds],
                    }
                    for doc, ds in results
                ]
            }
        )
    else:
        for _, diagnostics in results:
            for d in diagnostics:
                typer.echo(d.render())
        if skipped:
            typer.echo(
                f"note: skipped {len(skipped)} file(s) in the folders that are neither "
                "foonkit documents nor FOON graphs: "
                + ", ".join(skipped[:3])
                + (", ..." if len(skipped) > 3 else ""),
                err=True,
            )
        files = len(results)
        typer.echo(
            f"{files} file{'s' if files != 1 else ''} checked: {errors} error(s), "
            f"{warnings} warning(s).",
            err=bool(errors),
        )
    raise typer.Exit(2 if unreadable else 1 if errors else 0)


def register(app: typer.Typer) -> set[str]:
    app.command("validate")(validate)
    return {"validate"}
