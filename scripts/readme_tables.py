#!/usr/bin/env python3
"""Pastes the claims and overview tables of a `dad report` (default
results/reproduce/REPORT.md) into README.md between its `<!-- report:claims -->` and
`<!-- report:overview -->` markers, so the README's results are the report's, not typed.

Usage: scripts/readme_tables.py [REPORT.md]
"""

import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parents[1]
report = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else root / "results/reproduce/REPORT.md").read_text()
readme_path = root / "README.md"
readme = readme_path.read_text()


def table_after(heading):
    """The first Markdown table after the line starting with `heading`."""
    start = report.index(heading)
    lines = report[start:].splitlines()
    out, inside = [], False
    for line in lines[1:]:
        if line.startswith("|"):
            out.append(line)
            inside = True
        elif inside:
            break
    return "\n".join(out)


claims = table_after("## Claims of the paper")
overview_heading = next(l for l in report.splitlines() if l.startswith("## Overview"))
overview = table_after(overview_heading)
for name, table in (("claims", claims), ("overview", overview)):
    pattern = re.compile(rf"(<!-- report:{name} -->\n)(.*?)(<!-- /report:{name} -->)", re.S)
    if not pattern.search(readme):
        sys.exit(f"README.md: no <!-- report:{name} --> block")
    keep = pattern.search(readme).group(2)
    # Keep a leading sentence of the block (the overview's), replace the table.
    lead = "".join(l + "\n" for l in keep.splitlines() if l and not l.startswith("|"))
    readme = pattern.sub(lambda m: m.group(1) + lead + ("\n" if lead else "") + table + "\n" + m.group(3), readme)
readme_path.write_text(readme)
print(f"README.md: {claims.count(chr(10)) - 1} claim rows, {overview.count(chr(10)) - 1} overview rows")
