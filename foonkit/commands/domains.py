"""``foonkit domains``: the shipped domains, what they describe and what they hold."""

from __future__ import annotations

import typer

from ._common import FORMAT_OPTION, OutputFormat, examples, print_json, print_table


def domains(output: OutputFormat = FORMAT_OPTION) -> None:
    """List the shipped domains (for --domain): furniture, object classes, actions, labels."""
    from ..domains import load_domain
    from ..resources import domain_file, shipped_domains

    rows = []
    for name in shipped_domains():
        d = load_domain(name)
        rows.append(
            {
                "name": name,
                "description": d.description,
                "furniture": d.furniture,
                "objects": {cls: decl.count for cls, decl in d.objects.items()},
                "actions": sorted(d.actions),
                "labels": len(d.labels),
                "file": str(domain_file(name)),
            }
        )
    if output is OutputFormat.json:
        print_json(rows)
        return
    print_table(
        ["domain", "objects", "actions", "dataset labels", "description"],
        [
            [
                r["name"],
                ", ".join(f"{c} x{n}" if n > 1 else c for c, n in r["objects"].items()),
                len(r["actions"]),
                r["labels"],
                r["description"] or "",
            ]
            for r in rows
        ],
    )


def register(app: typer.Typer) -> set[str]:
    app.command("domains", epilog=examples("foonkit domains", "foonkit domains --format json"))(
        domains
    )
    return {"domains"}
