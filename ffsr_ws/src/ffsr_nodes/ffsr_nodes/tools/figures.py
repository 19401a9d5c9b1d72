# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
The analysis figures (PNG, matplotlib's Agg canvas: no display needed).

Each function draws one figure from plain arrays and writes it to ``out``: labelled
axes with units, a title and one legend. Units: every angle is in rad, the base
attitude included (the comparison table's unit too); lengths are in m, except the
small ones a reader could not see on a metre scale, which are in mm and say so (the
base CoM displacement, the goal error).

The code keeps to matplotlib 3.6's API: 3.6.3 is Ubuntu 24.04's python3-matplotlib,
which a ROS 2 Jazzy install and the Docker image run, beside the project lock's newer
version (test_figures_mpl36 draws every figure under both). So a figure-wide legend gets
a strip of its own (a sub-figure) rather than ``fig.legend(loc='outside ...')`` (3.7).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
import re

from matplotlib.colors import LinearSegmentedColormap, ListedColormap
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon
from matplotlib.ticker import MaxNLocator
import numpy as np

DPI = 120
SNAPSHOTS = 6          # robot drawings per path
SNAPSHOT_COLUMNS = 5
LEGEND_ROW = 0.32      # inches of legend strip per row of entries
MM = 1e3               # mm per m
# Line styles and markers of the paths: with the colours they tell ten paths apart
# even where one runs on top of another (the markers sit at different places).
LINE_STYLES = ('-', '--', '-.', ':', (0, (6, 2, 1, 2, 1, 2)))
MARKERS = ('o', 's', '^', 'D', 'v', 'P', 'X', '<', '>', 'h')
# The coupling factors of ffsr_core.coupling (MapInfo.factor) in words: what the
# factor measures and its raw unit; and the scalars (MapInfo.scalar).
FACTOR_WORDS = {
    'joint_to_base_rotational': ('base rotation caused by joint motion',
                                 'rad of base attitude per rad of joint motion'),
    'joint_to_base_translational': ('base CoM translation caused by joint motion',
                                    'm of base CoM motion per rad of joint motion'),
    'base_to_joint_rotational': ('joint motion per unit base rotation',
                                 'rad of joint motion per rad of base attitude'),
    'base_to_joint_translational': ('joint motion per unit base CoM translation',
                                    'rad of joint motion per m of base CoM motion'),
}
SCALAR_WORDS = {
    'sigma_max': 'largest singular value',
    'sigma_min': 'smallest singular value',
    'mean': 'mean of the largest and smallest singular values',
    'frobenius': 'Frobenius norm',
}
# How analyze_bag names a plan's inverse-kinematics pairing at the end of Run.label.
BRANCH_LABEL = re.compile(r'(A\d+)->(B\d+)$')


def joint_axis(k: int) -> str:
    """Return the axis label of joint k + 1 (rad)."""
    return f'joint {k + 1} (rad)'


@dataclass(frozen=True)
class Layer:
    """
    One map layer: values and the joint ranges lower, upper (2,) rad it covers.

    Values: (cells along joint 1, cells along joint 2): a map of two joints, or the joints-1-2
    slice of one of more (ffsr_core.planar_slice), which ``cut`` names: the angles (n - 2,) rad
    of joints 3..n it goes through (the map's titles say so; paths and end points are drawn
    projected onto joints 1 and 2).
    """

    values: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    cut: tuple[float, ...] = ()

    @property
    def note(self) -> str:
        """Return what the title adds for a slice ('' for a map of two joints)."""
        if not self.cut:
            return ''
        at = ', '.join(f'joint {k + 3} = {v:.2f} rad' for k, v in enumerate(self.cut))
        return f'\nslice at {at} (start cell); paths projected'

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (self.lower[0], self.upper[0], self.lower[1], self.upper[1])

    def centres(self, axis: int) -> np.ndarray:
        n = self.values.shape[axis]
        step = (self.upper[axis] - self.lower[axis]) / n
        return self.lower[axis] + (np.arange(n) + 0.5) * step

    def wrap(self, point) -> np.ndarray:
        """
        ``point`` (2,) rad with an outside coordinate wrapped into the map's range.

        A coordinate outside the map's range (a periodic joint's) is wrapped into it, so that it is
        drawn on the map.
        """
        point = np.asarray(point, dtype=float)
        span = self.upper - self.lower
        wrapped = self.lower + np.mod(point - self.lower, span)
        return np.where((point < self.lower) | (point > self.upper), wrapped, point)


# Compared by identity: two plans may share a label (a replan) and their arrays do not compare.
@dataclass(frozen=True, eq=False)
class Run:
    """
    One plan: its label, the planned joint path and what the simulator measured.

    The planned joint path is (K, n) rad; if the simulator executed it, what it measured at
    trajectory times t (M,) s: joint angles q (M, n) rad and base pose (M, 3) (x0, y0 m, theta0
    rad).

    The label ends with the plan's inverse-kinematics pairing ``A<i>->B<j>``
    (analyze_bag.branch_label), which names its end points on the figures.
    predicted_attitude: the base attitude (K,) rad ffsr_core predicts at the waypoints
    of ``path`` (attitude_change_along_path); goal: the end-effector goal point (2,) m.
    """

    label: str
    path: np.ndarray
    t: np.ndarray | None = None
    q: np.ndarray | None = None
    base: np.ndarray | None = None
    predicted_attitude: np.ndarray | None = None
    goal: np.ndarray | None = None

    @property
    def executed(self) -> bool:
        return self.t is not None and len(self.t) > 0

    @property
    def branch(self) -> tuple[str, str] | None:
        """('A<i>', 'B<j>') from the label, or None (a goal given as joints, say)."""
        match = BRANCH_LABEL.search(self.label)
        return match.groups() if match else None


def _colour(index: int):
    return f'C{index % 10}'


def _path_style(index: int, count: int) -> dict:
    """
    Line keywords of path ``index`` of ``count``.

    Its own colour, line style and marker (at an offset of its own), and a width that shrinks with
    the index, so a path drawn over an earlier one leaves the earlier one showing on both sides.
    """
    return {'color': _colour(index), 'ls': LINE_STYLES[index % len(LINE_STYLES)],
            'marker': MARKERS[index % len(MARKERS)], 'ms': 5, 'mec': 'k', 'mew': 0.5,
            'markevery': (0.02 + 0.08 * index / max(count, 1), 0.1),
            'lw': 1.2 + 2.4 * (count - 1 - index) / max(count - 1, 1)}


def _save(fig: Figure, out: Path) -> Path:
    fig.savefig(out, dpi=DPI)
    return out


def _figure(width: float, height: float, legend_rows: int = 0):
    """(figure, the sub-figure to draw in, the legend strip below it or None)."""
    fig = Figure(figsize=(width, height + LEGEND_ROW * legend_rows), layout='constrained')
    if not legend_rows:
        return fig, fig, None
    body, strip = fig.subfigures(2, 1, height_ratios=[height, LEGEND_ROW * legend_rows])
    return fig, body, strip


def _strip_legend(strip, handles: list, columns: int) -> None:
    strip.legend(handles=handles, loc='center', ncols=columns, fontsize=8, frameon=False)


def _rows(entries: int, columns: int) -> int:
    return -(-max(entries, 1) // columns)


def _map_axes(title: str, layer: Layer, legend_entries: int = 0, columns: int = 3):
    """(figure, sub-figure, axes, legend strip or None) of a joint-space map of ``layer``."""
    fig, body, strip = _figure(7.5, 6.0, _rows(legend_entries, columns) if legend_entries else 0)
    ax = body.add_subplot()
    ax.set_xlabel(joint_axis(0))
    ax.set_ylabel(joint_axis(1))
    ax.set_title(title + layer.note)
    return fig, body, ax, strip


def branch_endpoints(runs: list[Run]) -> dict[str, np.ndarray]:
    """
    Return the named start and goal configurations of the runs.

    {'A1': q (n,) rad, 'B1': ..., 'A2': ...} from each run's path ends and label (first run of a
    name wins).
    """
    ends = {}
    for run in runs:
        if run.branch and len(run.path):
            start, goal = run.branch
            ends.setdefault(start, np.asarray(run.path[0], dtype=float))
            ends.setdefault(goal, np.asarray(run.path[-1], dtype=float))
    return ends


def _mark_endpoints(ax, layer: Layer, endpoints: dict | None) -> None:
    """Draw a labelled white dot at each named start (A<i>) and goal (B<j>): joints 1, 2."""
    for name, q in (endpoints or {}).items():
        x, y = layer.wrap(np.asarray(q)[:2])
        ax.plot(x, y, 'o', color='w', mec='k', ms=7, zorder=5)
        ax.annotate(name, (x, y), xytext=(6, 6), textcoords='offset points', fontsize=10,
                    fontweight='bold', zorder=6,
                    bbox={'boxstyle': 'round,pad=0.15', 'fc': 'w', 'ec': 'k', 'lw': 0.5,
                          'alpha': 0.85})


def coupling_words(factor: str) -> tuple[str, str]:
    """
    Return (what the factor measures, with its scalar; its raw unit) of ``factor``.

    '<factor>, <scalar>' (MapInfo.factor and .scalar) or '<factor>'; a name ffsr_core does not have
    is shown as it is.
    """
    name, _, scalar = (part.strip() for part in factor.partition(','))
    words, units = FACTOR_WORDS.get(name, (name or 'coupling', 'factor units'))
    if scalar:
        words = f'{words} ({SCALAR_WORDS.get(scalar, scalar)})'
    return words, units


def coupling_figure(layer: Layer, out: Path,
                    factor: str = 'joint_to_base_rotational, sigma_max',
                    endpoints: dict | None = None) -> Path:
    """
    Heat map of the coupling layer in the factor's raw units.

    ``layer`` holds CSpaceMaps.coupling_raw; ``factor`` as :func:`coupling_words` reads it. With
    iso-lines, the hottest and coldest cells and the named ``endpoints``
    (:func:`branch_endpoints`).
    """
    words, units = coupling_words(factor)
    fig, body, ax, _ = _map_axes(f'Coupling map: {words}', layer)
    values = np.ma.masked_invalid(layer.values)
    low, high = float(values.min()), float(values.max())
    image = ax.imshow(values.T, origin='lower', extent=layer.extent, aspect='auto',
                      cmap='coolwarm', vmin=low, vmax=high, interpolation='nearest')
    body.colorbar(image, ax=ax, label=units)
    x, y = layer.centres(0), layer.centres(1)
    levels = MaxNLocator(6).tick_values(low, high)
    levels = levels[(levels > low) & (levels < high)]
    if len(levels):
        lines = ax.contour(x, y, values.T, levels=levels, colors='k', linewidths=0.7)
        ax.clabel(lines, fmt='%.3g', fontsize=7)
    hot = np.unravel_index(np.argmax(values), values.shape)
    cold = np.unravel_index(np.argmin(values), values.shape)
    ax.plot(x[hot[0]], y[hot[1]], '^', color='darkred', mec='w', ms=10)
    ax.plot(x[cold[0]], y[cold[1]], 'v', color='navy', mec='w', ms=10)
    _mark_endpoints(ax, layer, endpoints)
    ax.legend(handles=[Line2D([], [], color='k', lw=0.7, label='iso-coupling lines'),
                       Line2D([], [], ls='', marker='^', color='darkred',
                              label=f'hottest cell ({high:.3g})'),
                       Line2D([], [], ls='', marker='v', color='navy',
                              label=f'coldest cell ({low:.3g})')],
              loc='upper right', fontsize=8)
    return _save(fig, out)


def obstruction_figure(layer: Layer, out: Path, endpoints: dict | None = None) -> Path:
    """
    Draw the obstructed and free cells, with the named ``endpoints``.

    Obstructed: the arm or base touches an obstacle.

    (:func:`branch_endpoints`).
    """
    fig, _, ax, _ = _map_axes('Obstruction map (C-obstacles in joint space)', layer)
    ax.imshow(layer.values.T.astype(int), origin='lower', extent=layer.extent, aspect='auto',
              cmap=ListedColormap(['white', 'dimgray']), vmin=0, vmax=1,
              interpolation='nearest')
    _mark_endpoints(ax, layer, endpoints)
    ax.legend(handles=[Patch(fc='dimgray', label='obstructed'),
                       Patch(fc='white', ec='k', label='free')], loc='upper right')
    return _save(fig, out)


def periodic_segments(path: np.ndarray, lower: np.ndarray, upper: np.ndarray,
                      periodic) -> np.ndarray:
    """
    ``path`` (K, 2) wrapped into the ranges of its periodic joints.

    With a NaN row wherever it crosses a seam, so that a line plot breaks there.
    """
    path = np.array(path, dtype=float)
    for k in np.flatnonzero(periodic):
        span = upper[k] - lower[k]
        path[:, k] = lower[k] + np.mod(path[:, k] - lower[k], span)
    jumps = np.zeros(len(path), dtype=bool)
    for k in np.flatnonzero(periodic):
        jumps[1:] |= np.abs(np.diff(path[:, k])) > 0.5 * (upper[k] - lower[k])
    return np.insert(path, np.flatnonzero(jumps), np.nan, axis=0)


def hybrid_figure(layer: Layer, runs: list[Run], periodic, out: Path) -> Path:
    """
    Draw the hybrid map (obstructed cells black) with every planned path over it.

    Each in a style of its own, and the named start and goal configurations; joints 1 and 2 of
    paths of more joints (``periodic``: the flags of every joint).
    """
    fig, body, ax, strip = _map_axes('Hybrid map and planned paths', layer, len(runs))
    cmap = LinearSegmentedColormap.from_list(
        'hybrid', [(0.97, 0.97, 0.9), (0.99, 0.8, 0.45), (0.9, 0.35, 0.2)])
    values = np.ma.masked_invalid(layer.values)
    image = ax.imshow(values.T, origin='lower', extent=layer.extent, aspect='auto',
                      cmap=cmap.with_extremes(bad='black'), vmin=0.0, vmax=1.0,
                      interpolation='nearest')
    body.colorbar(image, ax=ax, label='hybrid value (0 best, 1 worst; obstructed: black)')
    handles = []
    for i, run in enumerate(runs):
        line = periodic_segments(run.path[:, :2], layer.lower, layer.upper, periodic[:2])
        handles += ax.plot(line[:, 0], line[:, 1], label=run.label, **_path_style(i, len(runs)))
    _mark_endpoints(ax, layer, branch_endpoints(runs))
    ax.set_xlim(layer.extent[:2])
    ax.set_ylim(layer.extent[2:])
    if strip is not None:
        _strip_legend(strip, handles, 3)
    return _save(fig, out)


def _panels(count: int, title: str, legend_entries: int, width: float = 3.4,
            height: float = 3.6):
    """
    (figure, ``count`` axes, legend strip) for per-run panels of the inertial frame.

    The axes in rows of SNAPSHOT_COLUMNS sharing x and y.
    """
    columns = min(SNAPSHOT_COLUMNS, max(count, 1))
    rows = _rows(count, columns)
    fig, body, strip = _figure(width * columns + 0.4, height * rows + 0.5,
                               _rows(legend_entries, max(columns, 3)))
    axes = list(body.subplots(rows, columns, squeeze=False, sharex=True, sharey=True).flat)
    for ax in axes[count:]:
        ax.set_axis_off()
    body.suptitle(title)
    return fig, axes[:count], strip, max(columns, 3)


def _inertial_axes(ax, obstacles) -> None:
    for polygon in obstacles:
        ax.add_patch(Polygon(polygon, closed=True, fc='0.6', ec='0.3'))
    ax.set_aspect('equal', adjustable='box')
    ax.set_xlabel('x (m)')
    ax.set_ylabel('y (m)')


def _no_execution(ax) -> None:
    ax.text(0.5, 0.5, 'no executed plan in the bag', transform=ax.transAxes,
            ha='center', va='center')


def _base_com_inset(ax, base: np.ndarray) -> None:
    """
    Draw an inset of the base CoM path relative to its start, in mm.

    A few cm of motion are invisible on the metre scale of the robot.
    """
    inset = ax.inset_axes([0.6, 0.03, 0.37, 0.3])
    shift = MM * (base[:, :2] - base[0, :2])
    inset.plot(shift[:, 0], shift[:, 1], color='navy', lw=1.0)
    inset.plot(0.0, 0.0, 'o', color='navy', ms=3)
    inset.set_aspect('equal', adjustable='datalim')
    inset.set_title('base CoM shift (mm)', fontsize=6, pad=2)
    inset.tick_params(labelsize=5, length=2, pad=1)
    inset.patch.set_alpha(0.85)


def snapshot_figure(robot, runs: list[Run], obstacles: list[np.ndarray], out: Path) -> Path:
    """
    Draw the robot in the inertial frame at several instants of each executed path (later: darker).

    With the base CoM and end-effector traces and an inset of the base CoM motion in mm (cf. the
    source paper's Figure 16). ``robot``: ffsr_core.RobotModel; obstacles: (V, 2) m each.
    """
    runs = [run for run in runs if run.executed]
    handles = [Patch(fc='0.6', ec='0.3', label='obstacle'),
               Patch(fill=False, ec=(0.1, 0.2, 0.6), label='base (later: darker)'),
               Line2D([], [], color='0.3', marker='o', ms=2.5, label='arm links'),
               Line2D([], [], color='navy', label='base CoM path (inset: mm)'),
               Line2D([], [], color='k', ls=':', label='end-effector path')]
    fig, axes, strip, columns = _panels(
        len(runs), 'Robot along each executed path (measured base motion)', len(handles))
    for i, (ax, run) in enumerate(zip(axes, runs)):
        _inertial_axes(ax, obstacles)
        kin = robot.forward_kinematics(run.q, run.base)
        for shade, k in zip(np.linspace(0.25, 1.0, SNAPSHOTS),
                            np.linspace(0, len(run.t) - 1, SNAPSHOTS).round().astype(int)):
            ax.add_patch(Polygon(kin.base_corners[k], closed=True, fill=False,
                                 ec=(0.1, 0.2, 0.6, shade), lw=1.2))
            arm = kin.joint_positions[k]
            ax.plot(arm[:, 0], arm[:, 1], '-o', color=_colour(i), alpha=shade, ms=2.5, lw=1.5)
        ax.plot(run.base[:, 0], run.base[:, 1], color='navy', lw=1.0)
        ax.plot(kin.end_effector[:, 0], kin.end_effector[:, 1], ':', color='k', lw=1.0)
        _base_com_inset(ax, run.base)
        ax.set_title(run.label, fontsize=9)
    _strip_legend(strip, handles, columns)
    return _save(fig, out)


def _draw_robot(ax, kin, k: int, colour, style: str) -> None:
    ax.add_patch(Polygon(kin.base_corners[k], closed=True, fill=False, ec=colour, lw=1.4,
                         ls=style))
    arm = kin.joint_positions[k]
    ax.plot(arm[:, 0], arm[:, 1], marker='o', ls=style, color=colour, ms=3.5, lw=2.2)


def workspace_figure(robot, runs: list[Run], obstacles: list[np.ndarray], out: Path) -> Path:
    """
    Draw the workspace per inverse-kinematics pairing, like the source paper's Figure 12.

    The obstacles, the robot at A and at B (as the first executed plan of that pairing left it:
    base where momentum conservation put it) and every executed plan's end-effector path, each in a
    style of its own. Runs without an ``A<i>->B<j>`` label share one panel.
    """
    executed = [run for run in runs if run.executed]
    groups: dict[str, list[Run]] = {}
    for run in executed:
        groups.setdefault('->'.join(run.branch) if run.branch else 'other', []).append(run)
    handles = [Patch(fc='0.6', ec='0.3', label='obstacle'),
               Line2D([], [], color='tab:green', marker='o', label='robot at A (start)'),
               Line2D([], [], color='tab:purple', marker='o', ls='--',
                      label='robot at B (goal)'),
               Line2D([], [], ls='', marker='x', color='k', ms=8, label='goal point')]
    handles += [Line2D([], [], label=run.label, **_path_style(i, len(executed)))
                for i, run in enumerate(executed)]
    fig, axes, strip, columns = _panels(max(len(groups), 1),
                                        'Workspace: the robot at A and B, end-effector paths',
                                        len(handles), width=5.0, height=5.0)
    if not groups:
        _no_execution(axes[0])
    for ax, (name, members) in zip(axes, groups.items()):
        _inertial_axes(ax, obstacles)
        first = members[0]
        ends = robot.forward_kinematics(first.q[[0, -1]], first.base[[0, -1]])
        _draw_robot(ax, ends, 0, 'tab:green', '-')
        _draw_robot(ax, ends, 1, 'tab:purple', '--')
        for end, point in zip(first.branch or ('A', 'B'), ends.end_effector):
            ax.annotate(end, point, xytext=(6, 6), textcoords='offset points',
                        fontweight='bold')
        for run in members:
            i = executed.index(run)
            tip = robot.forward_kinematics(run.q, run.base).end_effector
            ax.plot(tip[:, 0], tip[:, 1], **_path_style(i, len(executed)))
            if run.goal is not None:
                ax.plot(*run.goal, 'x', color='k', ms=8, zorder=5)
        ax.set_title(name)
    _strip_legend(strip, handles, columns)
    return _save(fig, out)


def _progress(q: np.ndarray) -> np.ndarray:
    """
    Fraction (K,) of the joint path's arc length travelled at each sample of ``q`` (K, n) rad.

    Periodic joints unwrapped: a time-free abscissa on which the planned and the executed path line
    up.
    """
    steps = np.linalg.norm(np.diff(np.unwrap(np.asarray(q, dtype=float), axis=0), axis=0),
                           axis=1)
    travelled = np.concatenate(([0.0], np.cumsum(steps)))
    return travelled / travelled[-1] if travelled[-1] > 0 else travelled


def attitude_figure(runs: list[Run], out: Path) -> Path:
    """
    Plot base attitude change predicted offline against the one the simulator measured.

    Predicted: Run.predicted_attitude along the planned path, dashed; measured: solid. Over the
    fraction of the joint path travelled (the free-floating base's attitude depends on the path,
    not on its timing), and below it measured minus predicted.
    """
    fig, body, _ = _figure(8.5, 6.6)
    top, bottom = body.subplots(2, 1, sharex=True, height_ratios=[2, 1])
    body.suptitle('Base attitude: predicted (ffsr_core) against measured (simulator)')
    for i, run in enumerate(runs):
        predicted = None
        if run.predicted_attitude is not None and len(run.path) > 1:
            predicted = (_progress(run.path),
                         np.unwrap(run.predicted_attitude) - run.predicted_attitude[0])
            top.plot(*predicted, color=_colour(i), ls='--', lw=1.2)
        if run.executed:
            s = _progress(run.q)
            measured = np.unwrap(run.base[:, 2]) - run.base[0, 2]
            top.plot(s, measured, color=_colour(i), lw=1.6, label=run.label)
            if predicted is not None:
                bottom.plot(s, measured - np.interp(s, *predicted), color=_colour(i),
                            ls=LINE_STYLES[i % len(LINE_STYLES)])
    top.set_ylabel('base attitude change (rad)')
    bottom.set_ylabel('measured - predicted (rad)')
    bottom.set_xlabel('fraction of the joint path travelled')
    bottom.ticklabel_format(axis='y', style='sci', scilimits=(-2, 2))
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
    if top.get_legend_handles_labels()[0]:
        top.legend(handles=top.get_legend_handles_labels()[0]
                   + [Line2D([], [], color='k', lw=1.6, label='measured'),
                      Line2D([], [], color='k', ls='--', lw=1.2, label='predicted')],
                   fontsize=7, ncols=2)
    else:
        _no_execution(top)
    return _save(fig, out)


def goal_error_figure(robot, runs: list[Run], out: Path) -> Path:
    """
    How close each executed plan brings the end effector to its goal point (Run.goal).

    The distance over trajectory time (log scale) and its final value, in mm. ``robot``:
    ffsr_core.RobotModel.
    """
    runs = [run for run in runs if run.executed and run.goal is not None]
    fig, body, _ = _figure(11.0, 4.6)
    left, right = body.subplots(1, 2, width_ratios=[3, 2])
    body.suptitle('End-effector distance from the goal point (measured base motion)')
    finals = []
    for i, run in enumerate(runs):
        tip = robot.forward_kinematics(run.q, run.base).end_effector
        distance = MM * np.linalg.norm(tip - np.asarray(run.goal), axis=1)
        # A log axis has no 0: an exact hit is drawn at 1 nm.
        left.plot(run.t, np.maximum(distance, 1e-6), color=_colour(i),
                  ls=LINE_STYLES[i % len(LINE_STYLES)], label=run.label)
        finals.append(distance[-1])
    left.set_yscale('log')
    left.set_xlabel('trajectory time (s)')
    left.set_ylabel('distance from the goal (mm)')
    left.grid(alpha=0.3, which='both')
    if not runs:
        _no_execution(left)
    rows = np.arange(len(runs))
    right.barh(rows, finals, color=[_colour(i) for i in rows])
    for row, value in zip(rows, finals):
        right.annotate(f'{value:.3g} mm', (value, row), xytext=(3, 0),
                       textcoords='offset points', va='center', fontsize=7)
    right.set_yticks(rows)
    right.set_yticklabels([run.label for run in runs], fontsize=7)
    right.invert_yaxis()
    right.set_xlabel('final goal error (mm)')
    right.margins(x=0.3)
    right.grid(alpha=0.3, axis='x')
    return _save(fig, out)


def _time_axes(rows: int, title: str) -> tuple[Figure, list]:
    fig = Figure(figsize=(8.5, 3.0 * rows + 0.6), layout='constrained')
    axes = list(fig.subplots(rows, 1, sharex=True).flat)
    axes[-1].set_xlabel('trajectory time (s)')
    fig.suptitle(title)
    return fig, axes


def _legend(ax) -> None:
    """Draw the legend of a time plot, or a note that the bag held no execution."""
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, ncols=2)
    else:
        _no_execution(ax)


def joint_figure(runs: list[Run], out: Path) -> Path:
    """Measured joint angles over time (periodic joints unwrapped), one panel per joint."""
    joints = max((run.path.shape[1] for run in runs if len(run.path)), default=2)
    fig, axes = _time_axes(joints, 'Joint angles during execution (simulator)')
    for i, run in enumerate(runs):
        if run.executed:
            for k, ax in enumerate(axes):
                ax.plot(run.t, np.unwrap(run.q[:, k]), color=_colour(i),
                        ls=LINE_STYLES[i % len(LINE_STYLES)], label=run.label)
    for k, ax in enumerate(axes):
        ax.set_ylabel(joint_axis(k))
        ax.grid(alpha=0.3)
    _legend(axes[0])
    return _save(fig, out)


def base_figure(runs: list[Run], out: Path) -> Path:
    """Measured base attitude change (rad) and base CoM displacement (mm) over time."""
    fig, axes = _time_axes(2, 'Base disturbance during execution (simulator)')
    for i, run in enumerate(runs):
        if run.executed:
            style = {'color': _colour(i), 'ls': LINE_STYLES[i % len(LINE_STYLES)]}
            change = run.base - run.base[0]
            axes[0].plot(run.t, np.unwrap(run.base[:, 2]) - run.base[0, 2], label=run.label,
                         **style)
            axes[1].plot(run.t, MM * np.hypot(change[:, 0], change[:, 1]), **style)
    axes[0].set_ylabel('base attitude change (rad)')
    axes[1].set_ylabel('base CoM displacement (mm)')
    for ax in axes:
        ax.grid(alpha=0.3)
    _legend(axes[0])
    return _save(fig, out)


def replanning_figure(robot, layer: Layer, chain: list[Run], handovers: list[float],
                      planned_tips: list[np.ndarray], periodic, obstacles: list[np.ndarray],
                      out: Path) -> Path:
    """
    Draw one goal reached with replans: the original plan and every replan, as planned and done.

    Left, joint space over the obstruction layer of the last maps (joints 1-2; a slice and the
    paths projected for more joints): each plan's planned path (thin) and the part of it
    executed (thick), a dot where the next one took over. Right,
    the workspace with the last obstacles: the end-effector paths likewise, the robot at the
    start and where it ended. ``chain``: Runs of the plans in order (the first, then each
    replan); ``handovers``: the trajectory time (s) at which each replan took over;
    ``planned_tips``: each plan's end-effector path (K, 2) m as planned (executed from its
    start state).
    """
    fig, body, strip = _figure(11.0, 5.0, _rows(len(chain) + 4, 3))
    joint_ax, work_ax = body.subplots(1, 2)
    body.suptitle('Replanning while an obstacle moves: original and replanned paths')
    joint_ax.imshow(np.asarray(layer.values, dtype=float).T, origin='lower',
                    extent=layer.extent, aspect='auto', cmap='Greys', vmin=0, vmax=1.5,
                    interpolation='nearest')
    joint_ax.set_xlabel(joint_axis(0))
    joint_ax.set_ylabel(joint_axis(1))
    joint_ax.set_title('joint space (obstructed cells grey, last maps)' + layer.note,
                       fontsize='medium')
    _inertial_axes(work_ax, obstacles)
    work_ax.set_title('workspace: end-effector paths (last obstacles)')
    handles = []
    ends = list(handovers) + [None]
    for i, (run, end, planned_tip) in enumerate(zip(chain, ends, planned_tips)):
        colour = _colour(i)
        name = 'original plan' if i == 0 else f'replan {i}'
        planned = periodic_segments(run.path[:, :2], layer.lower, layer.upper, periodic[:2])
        joint_ax.plot(planned[:, 0], planned[:, 1], color=colour, lw=0.8, ls='--')
        work_ax.plot(planned_tip[:, 0], planned_tip[:, 1], color=colour, lw=0.8, ls='--')
        handles.append(Line2D([], [], color=colour, lw=2.2, label=f'{name}: {run.label}'))
        if not run.executed:
            continue
        done = run.t <= (np.inf if end is None else end + 1e-9)
        executed = periodic_segments(run.q[done][:, :2], layer.lower, layer.upper,
                                     periodic[:2])
        joint_ax.plot(executed[:, 0], executed[:, 1], color=colour, lw=2.2)
        tip = robot.forward_kinematics(run.q, run.base).end_effector
        work_ax.plot(tip[done, 0], tip[done, 1], color=colour, lw=2.2)
        if end is not None and done.any():
            joint_ax.plot(*layer.wrap(run.q[done][-1][:2]), 'o', color='k', ms=5, zorder=5)
            work_ax.plot(*tip[done][-1], 'o', color='k', ms=5, zorder=5)
    first, last = chain[0], next((r for r in reversed(chain) if r.executed), None)
    if first.executed and last is not None:
        start = robot.forward_kinematics(first.q[0], first.base[0])
        stop = robot.forward_kinematics(last.q[-1], last.base[-1])
        for kin, colour, style in ((start, 'tab:green', '-'), (stop, 'tab:purple', '--')):
            work_ax.plot(*np.vstack((kin.base_pose[:2], kin.joint_positions)).T,
                         color=colour, ls=style, marker='o', ms=3)
    if first.goal is not None:
        work_ax.plot(*first.goal, 'x', color='k', ms=8, zorder=5)
    handles += [Line2D([], [], color='0.3', lw=0.8, ls='--', label='planned, not executed'),
                Line2D([], [], ls='', marker='o', color='k', label='hand-over'),
                Line2D([], [], color='tab:green', marker='o', label='robot at the start'),
                Line2D([], [], color='tab:purple', ls='--', marker='o',
                       label='robot at the end')]
    _strip_legend(strip, handles, 3)
    return _save(fig, out)
