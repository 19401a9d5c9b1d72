# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
ffsr_core's imports form a strict stack (docs/design.md, "Layers").

Read with ast, nothing imported: every ``ffsr_core`` import of every module must point
to a lower layer or stay inside its own sub-package, and sit at module level (an
import inside a function is how a cycle hides).
"""

import ast
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / 'ffsr_core'

# Layer of each top-level part of ffsr_core, lowest first. A module may import its own
# part and any part of a strictly lower layer; parts on one layer are independent.
LAYERS = {
    'allocator': 0, 'geometry': 0, 'text': 0,
    'robot': 1,
    'coupling': 2, 'dynamics': 2,
    'cspace': 3,
    'scenario': 4,
    'simulation': 5, 'problem': 5,
    'evaluation': 6,
    'planning': 7,
    'report': 8,
}


def part_of(module: str) -> str:
    """'ffsr_core.cspace.grid' -> 'cspace'; 'ffsr_core.scenario' -> 'scenario'."""
    return module.split('.')[1]


def modules():
    """(dotted name, path) of every module except the package's public face."""
    for path in sorted(PACKAGE.rglob('*.py')):
        relative = path.relative_to(PACKAGE.parent).with_suffix('')
        name = '.'.join(relative.parts)
        if name != 'ffsr_core.__init__':
            yield name.removesuffix('.__init__'), path


def ffsr_imports(tree: ast.Module):
    """Return (imported ffsr_core module, line, at module level) of every import in ``tree``."""
    top = {id(node) for node in tree.body}
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [alias.name for alias in node.names]
        else:
            continue
        for name in names:
            if name == 'ffsr_core' or name.startswith('ffsr_core.'):
                yield name, node.lineno, id(node) in top


MODULES = list(modules())


def test_every_part_has_a_layer():
    parts = {part_of(name) for name, _ in MODULES if name.count('.') >= 1}
    assert parts <= set(LAYERS), f'add {sorted(parts - set(LAYERS))} to LAYERS and design.md'


@pytest.mark.parametrize('name, path', MODULES, ids=[name for name, _ in MODULES])
def test_imports_point_down_the_stack(name, path):
    own = part_of(name)
    problems = []
    for imported, line, at_top in ffsr_imports(ast.parse(path.read_text())):
        if imported == 'ffsr_core':
            problems.append(f"line {line}: imports the package's public face from inside it")
            continue
        target = part_of(imported)
        if not at_top:
            problems.append(f'line {line}: {imported} imported inside a function')
        if target != own and LAYERS[target] >= LAYERS[own]:
            problems.append(f'line {line}: {own} (layer {LAYERS[own]}) imports {imported} '
                            f'(layer {LAYERS[target]})')
    assert not problems, f'{name}: ' + '; '.join(problems)


def test_the_checker_sees_an_upward_import(tmp_path):
    # The check itself must be able to fail: an upward import and a hidden one.
    tree = ast.parse('from ffsr_core.planning import plan\n'
                     'def f():\n    from ffsr_core.report import main\n')
    found = list(ffsr_imports(tree))
    assert found == [('ffsr_core.planning', 1, True), ('ffsr_core.report', 3, False)]
