"""``foonkit validate``: check plans, FOON files, domains, scenes, detections, programs and
traces."""

from __future__ import annotations

from pathlib import Path

import typer

from ..resources import shipped_domains
from ._common import FORMAT_OPTION, OutputFormat, examples, print_json


def validate(
    paths: list[Path] = typer.Argument(..., metavar="PATH", help="Files or folders to check."),
    output: OutputFormat = FORMAT_OPTION,
    domain: str = typer.Option(
        None,
        "--domain",
        metavar="NAME|PATH|auto",
        help="Also check plans against this domain: a shipped one ("
        + ", ".join(shipped_domains())
        + "), a domain file, or 'auto' for the domain each plan names.",
    ),
    all_cycles: bool = typer.Option(
        False,
        "--all-cycles",
        help="Report every dependency cycle in networks, also a state revisited in its "
        "recipe (a bowl emptied again), which is allowed and not reported by default.",
    ),
) -> None:
    """Check files; exit 0 when no errors (warnings allowed), 1 on errors, 2 when a file
    cannot be read or parsed at all."""
    from ..check.load import scan
    from ..check.plan import cycle_diagnostics
    from ..diagnostics import Severity

    if domain:
        from ..check.domain import check_plan_against_domain
        from ..domains import load_domain, named_domain
    fixed = load_domain(domain) if domain and domain != "auto" else None
    docs, skipped = scan(paths)
    results = []
    for doc, _ in docs:
        diagnostics = list(doc.diagnostics)
        plan = doc.plan
        if plan is not None and all_cycles and plan.kind == "network":
            diagnostics = [d for d in diagnostics if d.code != "FK109"]
            diagnostics += cycle_diagnostics(plan, doc.path, revisits=True)
        if plan is not None and domain:
            if fixed is not None:
                against = fixed
            elif plan.metadata.domain:
                against = named_domain(plan.metadata.domain, doc.path)
            else:
                against = None
            if against is not None:
                diagnostics += check_plan_against_domain(plan, against, path=doc.path)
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


EXAMPLES = examples(
    "foonkit validate plan.json",
    "foonkit validate --domain auto plans/",
    "foonkit validate --format json examples/foon/subgraphs",
)


def register(app: typer.Typer) -> set[str]:
    app.command("validate", epilog=EXAMPLES)(validate)
    return {"validate"}
