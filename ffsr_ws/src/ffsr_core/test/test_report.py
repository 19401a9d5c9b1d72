"""Comparison report: one row per planner and pairing, table and CSV, CLI."""

import csv

from ffsr_core.planning.interface import PLANNERS
from ffsr_core.report import COLUMNS, comparison_report, main


def test_report_rows_table_and_csv(tmp_path, capsys):
    rows = comparison_report("default", print_table=False)
    assert [(r.planner, r.branch) for r in rows] == \
        [(p, b) for p in PLANNERS for b in ("A1->B1", "A2->B2")]
    assert all(r.status == "NONE" and 0 < r.metrics.eva < 1 and r.planning_time_ms > 0 for r in rows)

    out = tmp_path / "report.csv"
    assert main(["--csv", str(out), "--planners", "shortest", "liu_apf"]) == 0
    printed = capsys.readouterr().out
    for _, header, _ in COLUMNS:
        assert header in printed
    with open(out) as f:
        table = list(csv.DictReader(f))
    assert [(r["planner"], r["branch"]) for r in table] == \
        [("shortest", "A1->B1"), ("shortest", "A2->B2"), ("liu_apf", "A1->B1"), ("liu_apf", "A2->B2")]
    assert main(["--scenario", "no_such_scenario"]) == 2
