# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Comparison report: every planner on a scenario, both inverse-kinematics pairings.

``comparison_report(scenario)`` plans the scenario with each registered planner for
the branch pairings A1->B1 and A2->B2 (start and goal on the same elbow; a scenario
whose start or goal is given as joints has the single pairing "joints") and prints one
table, readable at 100 columns (NARROW_COLUMNS): planner, branch, status, Eva, joint
length (rad), Cartesian length (m), peak |d theta0| (rad), planning time (ms; per-map
set-up such as search graphs is done before, see interface.prepare_planners). With
``--full`` every metric (COLUMNS, explained in GLOSSARY); the CSV always holds every
metric (METRIC_KEYS). Metrics: evaluation.metrics.

Command line: ``python -m ffsr_core.report`` or ``ffsr_compare [--scenario PATH]
[--csv FILE] [--planners NAME ...] [--ompl] [--full]``; ``--ompl`` adds OMPL's planners
(SAMPLING_PLANNERS: random, so each run differs a little) after ffsr's, side by side.

The table, glossary and CSV writers (``text_table``, ``markdown_table``, ``glossary``,
``write_table_csv``) take rows as mappings and columns as (key, header, format)
triples, so that other tables (ffsr_nodes' analyze_bag: the planning columns beside
the simulator's) share them.
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Mapping, Sequence
import csv
from dataclasses import dataclass, fields
import math
import sys

from ffsr_core.evaluation.metrics import PathMetrics
from ffsr_core.planning.interface import plan, PLANNERS, prepare_planners, SAMPLING_PLANNERS
from ffsr_core.problem.space import planning_problem, scenario_maps
from ffsr_core.scenario import DEFAULT_SCENARIO, load_scenario, ScenarioError

# (start branch, goal branch) pairings of a point-to-point scenario.
BRANCH_PAIRINGS = ((1, 1), (2, 2))
NAN = float('nan')
# Table columns: (row key, header, format: a str.format pattern or a function).
Columns = Sequence[tuple[str, str, object]]
# PathMetrics.final_base_pose as three flat values (CSV columns).
POSE_KEYS = ('final_base_x', 'final_base_y', 'final_base_theta')
# Every PathMetrics value by name, final_base_pose flattened (the CSV's metric columns).
METRIC_KEYS = tuple(f.name for f in fields(PathMetrics) if f.name != 'final_base_pose') \
    + POSE_KEYS


def yes_no(value) -> str:
    """Return a flag as a table cell."""
    return 'yes' if value else 'no'


NAME_COLUMNS = (
    ('planner', 'planner', '{}'),
    ('branch', 'branch', '{}'),
    ('status', 'status', '{}'),
)
# Every planning metric (and the planning time), in the full tables.
METRIC_COLUMNS = (
    ('eva', 'Eva', '{:.4f}'),
    ('joint_length', 'joint len [rad]', '{:.4f}'),
    ('cartesian_length', 'Cart. len [m]', '{:.4f}'),
    ('min_clearance', 'clearance [rad]', '{:.4f}'),
    ('peak_attitude_change', 'peak |dth0| [rad]', '{:.4f}'),
    ('final_attitude_change', 'final dth0 [rad]', '{:+.4f}'),
    ('total_attitude_variation', 'total |dth0| [rad]', '{:.4f}'),
    ('peak_base_displacement', 'peak base disp [m]', '{:.4f}'),
    ('comprehensive_score', 'score', '{:.4f}'),
    ('collides_in_motion', 'collides', yes_no),
    ('planning_time_ms', 'time [ms]', '{:.1f}'),
)
# Where the executed plan ends: the end effector's distance from the goal point and the
# base's final attitude.
END_COLUMNS = (
    ('goal_error', 'goal err [m]', '{:.1e}'),
    ('final_base_theta', 'final th0 [rad]', '{:+.5f}'),
)
COLUMNS = NAME_COLUMNS + METRIC_COLUMNS + END_COLUMNS
# The console table of ffsr_compare: readable at 100 columns (--full: COLUMNS).
NARROW_COLUMNS = NAME_COLUMNS + (
    ('eva', 'Eva', '{:.4f}'),
    ('joint_length', 'joint [rad]', '{:.4f}'),
    ('cartesian_length', 'Cart [m]', '{:.4f}'),
    ('peak_attitude_change', 'peak |dth0| [rad]', '{:.4f}'),
    ('planning_time_ms', 'time [ms]', '{:.1f}'),
)
# What each column means (by row key), for the glossary under a Markdown table.
# Attitudes: the base's angle theta0 in the inertial frame "world", rad.
GLOSSARY = {
    'planner': 'planning algorithm (ffsr_core.PLANNERS)',
    'branch': 'inverse-kinematics branches of start A and goal B (A1->B1: elbow branch 1 at '
              'both ends; joints: endpoints given as joint angles)',
    'status': "planning result, the PlanPath.srv error code's name (NONE: success)",
    'eva': 'mean hybrid-map value along the joint path, samples equally spaced in joint arc '
           'length, in [0, 1]: lower is colder, the base is disturbed less',
    'joint_length': 'joint-space path length, rad',
    'cartesian_length': 'path length of the end effector, m',
    'min_clearance': 'smallest joint-space distance from the path to an obstructed cell, rad',
    'peak_attitude_change': 'largest |theta0 - theta0 at start| along the motion, rad '
                            '(dth0: change of the base attitude theta0)',
    'final_attitude_change': 'theta0 at the end minus theta0 at the start, rad',
    'total_attitude_variation': 'integral of |d theta0| along the motion, rad',
    'peak_base_displacement': 'largest distance of the base centre of mass from its start, m',
    'comprehensive_score': "the source paper's weighted score of normalised Cartesian length "
                           'and Eva (lower is better)',
    'collides_in_motion': 'whether the arm or base touches an obstacle with the base where '
                          'momentum conservation puts it (predicted)',
    'planning_time_ms': 'planning time, ms (per-map set-up done before)',
    'goal_error': "distance of the end effector's final position from the goal point B, m",
    'final_base_theta': 'base attitude theta0 at the end of the motion, rad (frame world)',
}


def metric_values(metrics) -> dict:
    """
    Every PathMetrics value by METRIC_KEYS; all NaN for None (planning failed).

    Of ffsr_core's PathMetrics or any object with its field names (ffsr_msgs/PathMetrics).
    """
    if metrics is None:
        return dict.fromkeys(METRIC_KEYS, NAN)
    values = {key: getattr(metrics, key) for key in METRIC_KEYS if key not in POSE_KEYS}
    values.update(zip(POSE_KEYS, (float(v) for v in metrics.final_base_pose)))
    return values


@dataclass(frozen=True)
class ReportRow:
    """One planner on one pairing; metrics is None when planning failed."""

    planner: str
    branch: str
    status: str
    planning_time_ms: float
    metrics: PathMetrics | None

    def as_dict(self) -> dict:
        """
        Flat values: the names above and every PathMetrics value.

        (METRIC_KEYS; NaN on failure).
        """
        return {'planner': self.planner, 'branch': self.branch, 'status': self.status,
                **metric_values(self.metrics), 'planning_time_ms': self.planning_time_ms}


def _pairings(scenario):
    if scenario.start.point is None or scenario.goal.point is None:
        return [(None, None, 'joints')]
    return [(s, g, f'A{s}->B{g}') for s, g in BRANCH_PAIRINGS]


def comparison_report(scenario=DEFAULT_SCENARIO, planners=PLANNERS, print_table: bool = True,
                      columns: Columns = NARROW_COLUMNS, **options) -> list[ReportRow]:
    """
    Plan ``scenario`` with every planner and pairing and return the rows.

    ``scenario``: a Scenario, or a name / path for load_scenario. Print the table of ``columns`` on
    stdout (unless ``print_table`` is False). ``options`` go to every ``plan`` call.
    """
    if not hasattr(scenario, 'robot'):
        scenario = load_scenario(scenario)
    maps = scenario_maps(scenario)
    # Graphs and field layers are built once per maps, before the clock runs.
    prepare_planners(planning_problem(scenario, maps), planners)
    rows = []
    for name in planners:
        for start_branch, goal_branch, label in _pairings(scenario):
            result = plan(scenario, name, maps=maps, start_branch=start_branch,
                          goal_branch=goal_branch, **options)
            rows.append(ReportRow(name, label, result.status.name, 1e3 * result.planning_time,
                                  result.metrics))
    if print_table:
        print(f'scenario {scenario.name}: {scenario.robot.name}, {scenario.base_mode}, '
              f'grid {scenario.grid.shape}')
        print(report_table(rows, columns))
    return rows


def table_cells(rows: Iterable[Mapping], columns: Columns) -> list[list[str]]:
    """
    Return the header line, then a line per row.

    Each column's ``format`` of ``row[key]``, '-' for a NaN (a metric that failed planning or
    execution left unknown).
    """
    def cell(value, fmt):
        if isinstance(value, float) and math.isnan(value):
            return '-'
        return fmt(value) if callable(fmt) else fmt.format(value)
    return [[header for _, header, _ in columns]] + [
        [cell(row[key], fmt) for key, _, fmt in columns] for row in rows]


def _widths(cells: list[list[str]]) -> list[int]:
    return [max(len(line[i]) for line in cells) for i in range(len(cells[0]))]


def text_table(rows: Iterable[Mapping], columns: Columns = COLUMNS, left: int = 3) -> str:
    """
    Return an aligned plain-text table.

    The first ``left`` columns (names) left-aligned, the others (numbers) right-aligned, a dashed
    rule under the header.
    """
    cells = table_cells(rows, columns)
    widths = _widths(cells)
    lines = ['  '.join(c.ljust(w) if i < left else c.rjust(w)
                       for i, (c, w) in enumerate(zip(line, widths))) for line in cells]
    lines.insert(1, '  '.join('-' * w for w in widths))
    return '\n'.join(lines)


def markdown_table(rows: Iterable[Mapping], columns: Columns = COLUMNS) -> str:
    """Return a Markdown table with aligned columns (reads well in a terminal too)."""
    cells = [[c.replace('|', r'\|') for c in line] for line in table_cells(rows, columns)]
    widths = _widths(cells)
    lines = ['| ' + ' | '.join(c.ljust(w) for c, w in zip(line, widths)) + ' |'
             for line in cells]
    lines.insert(1, '|' + '|'.join('-' * (w + 2) for w in widths) + '|')
    return '\n'.join(lines)


def glossary(columns: Columns, descriptions: Mapping[str, str]) -> str:
    """
    Return a Markdown list.

    Each column's header and what it means (``descriptions`` by row key), in column order.
    """
    return '\n'.join(f'- `{header}`: {descriptions[key]}' for key, header, _ in columns)


def write_table_csv(rows: Sequence[Mapping], path, fieldnames: Sequence[str] | None = None
                    ) -> None:
    """
    Write the rows as CSV at full precision.

    header: ``fieldnames`` (default: the first row's keys; none without rows).
    """
    if fieldnames is None:
        fieldnames = list(rows[0]) if rows else []
    with open(path, 'w', newline='') as f:
        writer = csv.DictWriter(f, fieldnames=list(fieldnames))
        writer.writeheader()
        writer.writerows(rows)


def report_table(rows: list[ReportRow], columns: Columns = NARROW_COLUMNS) -> str:
    """Return the rows as an aligned text table."""
    return text_table([row.as_dict() for row in rows], columns)


def write_csv(rows: list[ReportRow], path) -> None:
    """Write the rows as CSV, every metric included (header: ReportRow.as_dict's keys)."""
    write_table_csv([row.as_dict() for row in rows], path)


def main(argv=None) -> int:
    """ffsr_compare: print the comparison table (and optionally write it as CSV)."""
    parser = argparse.ArgumentParser(prog='ffsr_compare', description=__doc__.split('\n\n')[0])
    parser.add_argument('--scenario', default=DEFAULT_SCENARIO,
                        help='shipped scenario name or YAML path (default: %(default)s)')
    parser.add_argument('--csv', metavar='FILE', help='also write the table as CSV')
    parser.add_argument('--planners', nargs='+', default=list(PLANNERS), metavar='NAME',
                        help='planners to compare (default: all)')
    parser.add_argument('--ompl', action='store_true',
                        help="add OMPL's planners (" + ', '.join(SAMPLING_PLANNERS) + ') after '
                        "ffsr's, side by side")
    parser.add_argument('--full', action='store_true',
                        help='print every metric (about 230 columns wide); default: a table '
                             'readable at 100 columns (the CSV has every metric either way)')
    args = parser.parse_args(argv)
    try:
        scenario = load_scenario(args.scenario)
    except (ScenarioError, FileNotFoundError) as exc:
        print(f'ffsr_compare: {exc}', file=sys.stderr)
        return 2
    planners = [*args.planners, *(p for p in SAMPLING_PLANNERS if args.ompl
                                  and p not in args.planners)]
    rows = comparison_report(scenario, planners, columns=COLUMNS if args.full else NARROW_COLUMNS)
    if args.csv:
        write_csv(rows, args.csv)
    return 0


if __name__ == '__main__':
    sys.exit(main())
