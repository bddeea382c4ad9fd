#!/usr/bin/env python3
"""Writes the README's "result at a glance" table from a `dad report` (default
results/page/report.md, which scripts/results_page.sh makes): one row per claim of the paper,
its verdict under each DaD preset, between README.md's `<!-- report:glance -->` and
`<!-- /report:glance -->` markers. The README's verdicts are the report's, never typed.

Usage: scripts/readme_tables.py [REPORT.md]
"""

import pathlib
import re
import sys

root = pathlib.Path(__file__).resolve().parents[1]
report = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else root / "results/page/report.md").read_text()
readme_path = root / "README.md"
readme = readme_path.read_text()

lines = report.splitlines()
start = next(i for i, l in enumerate(lines) if l.startswith("## Claims of the paper"))
rows = {}
order = []
for line in lines[start + 1:]:
    if line.startswith("## "):
        break
    if not line.startswith("| ") or line.startswith("| figure") or line.startswith("|---"):
        continue
    cells = [c.strip() for c in line.strip("|").split(" | ")]
    figure, says, preset, verdict = cells[0], cells[1], cells[2], cells[-1]
    key = (figure, says)
    if key not in rows:
        rows[key] = {}
        order.append(key)
    rows[key][preset] = verdict
presets = [p for p in ("authors", "aligned") if any(p in r for r in rows.values())]
table = ["| figure | the paper says | " + " | ".join(f"verdict, {p} DaD" for p in presets) + " |",
         "|---|---|" + "---|" * len(presets)]
for key in order:
    table.append(f"| {key[0]} | {key[1]} | " + " | ".join(rows[key].get(p, "-") for p in presets) + " |")
text = "\n".join(table)
pattern = re.compile(r"(<!-- report:glance -->\n)(.*?)(<!-- /report:glance -->)", re.S)
if not pattern.search(readme):
    sys.exit("README.md: no <!-- report:glance --> block")
readme = pattern.sub(lambda m: m.group(1) + text + "\n" + m.group(3), readme)
readme_path.write_text(readme)
print(f"README.md: {len(order)} claims, presets {', '.join(presets)}")
