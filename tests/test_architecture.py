"""The architecture as a check: machines are plug-ins that no generic module knows.

* A **generic module** is a module at the top of a hydro package (``hydro_plants/plant_node.py``,
  ``hydro_identification/identify_cli.py``, ...); a **machine folder** is a sub-package
  (``hydro_plants/forestry_crane/``, ...). A generic module imports no machine folder, names
  no installed machine or machine namespace in its code (docstrings and comments aside) and
  holds no per-machine table; machine folders do not import each other.
* Packages import downwards only: hydro_msgs_py <- hydro_plants <- hydro_controllers <-
  hydro_recording <- hydro_identification <- hydro_scenarios (each may import those left of
  it), and no module-level import cycle exists.
* The registry lists exactly the installed machines, controller families and identification
  models (the entry points the packages' setup.py declare), and every one of them loads.
"""
from __future__ import annotations

import ast
import configparser
import re
from pathlib import Path

import pytest

from hydro_msgs_py import plugins

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / 'ros_ws' / 'src'
LAYERS = ('hydro_msgs_py', 'hydro_plants', 'hydro_controllers', 'hydro_recording',
          'hydro_identification', 'hydro_scenarios')
PACKAGES = tuple(p for p in LAYERS if (SRC / p / p).is_dir())


def modules() -> dict[str, Path]:
    """module name -> file of every hydro module."""
    out = {}
    for pkg in PACKAGES:
        base = SRC / pkg
        for f in sorted((base / pkg).rglob('*.py')):
            rel = f.relative_to(base).with_suffix('')
            parts = rel.parts[:-1] if rel.name == '__init__' else rel.parts
            out['.'.join(parts)] = f
    return out


MODULES = modules()


def machine_folder(module: str) -> str | None:
    """``hydro_pkg.<folder>`` when ``module`` lies in a sub-package, else None."""
    parts = module.split('.')
    if len(parts) >= 2 and (SRC / parts[0] / parts[0] / parts[1]).is_dir():
        return f'{parts[0]}.{parts[1]}'
    return None


def imports(module: str, top_level_only: bool = False) -> set[str]:
    """The hydro modules ``module`` imports (resolved to module names, relative imports too);
    ``top_level_only``: only the imports executed when the module is imported."""
    tree = ast.parse(MODULES[module].read_text())
    nodes = tree.body if top_level_only else list(ast.walk(tree))
    if top_level_only:     # also what sits in module-level if/try blocks
        stack, nodes = list(nodes), []
        while stack:
            n = stack.pop()
            nodes.append(n)
            if isinstance(n, (ast.If, ast.Try)):
                stack.extend(n.body + n.orelse + getattr(n, 'finalbody', [])
                             + [h for x in getattr(n, 'handlers', []) for h in x.body])
    out: set[str] = set()
    pkg_parts = module.split('.') if MODULES[module].name == '__init__.py' \
        else module.split('.')[:-1]
    for n in nodes:
        if isinstance(n, ast.Import):
            names = [a.name for a in n.names]
        elif isinstance(n, ast.ImportFrom):
            base = n.module or ''
            if n.level:
                head = pkg_parts[:len(pkg_parts) - n.level + 1]
                base = '.'.join(head + ([base] if base else []))
            names = [base] + [f'{base}.{a.name}' for a in n.names]
        else:
            continue
        for name in names:
            while name and name not in MODULES:
                name = name.rpartition('.')[0]
            if name and name != module:
                out.add(name)
    return out


def code_strings(path: Path) -> list[tuple[int, str]]:
    """String constants of a module's code, docstrings left out."""
    tree = ast.parse(path.read_text())
    docs = set()
    for n in ast.walk(tree):
        if isinstance(n, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = n.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                docs.add(id(body[0].value))
    return [(n.lineno, n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs]


GENERIC = sorted(m for m in MODULES if machine_folder(m) is None)


def test_there_are_generic_modules_and_machine_folders():
    assert len(GENERIC) > 30
    assert {'hydro_plants.forestry_crane', 'hydro_plants.pneumatic_cylinder',
            'hydro_controllers.forestry_crane', 'hydro_identification.forestry_crane'} <= {
        machine_folder(m) for m in MODULES}


@pytest.mark.parametrize('module', GENERIC)
def test_a_generic_module_imports_no_machine_folder(module):
    bad = sorted(m for m in imports(module) if machine_folder(m) is not None)
    assert not bad, f'{module} imports machine modules {bad}'


@pytest.mark.parametrize('module', GENERIC)
def test_a_generic_module_names_no_machine(module):
    names = set(plugins.machine_names())
    namespaces = {plugins.interface(n).namespace for n in names}
    folder = re.compile(r'\bhydro_\w+\.(' + '|'.join(
        sorted({machine_folder(m).split('.')[1] for m in MODULES if machine_folder(m)})) + r')\b')
    bad = []
    for line, text in code_strings(MODULES[module]):
        words = set(re.findall(r'[a-z_]+', text))
        if words & names or any(text == ns or text.startswith(ns + '/') for ns in namespaces) \
                or folder.search(text):
            bad.append((line, text))
    assert not bad, f'{module} names machines in its code: {bad}'


def test_machine_folders_do_not_import_each_other():
    for module in MODULES:
        mine = machine_folder(module)
        if mine is None:
            continue
        other = sorted(m for m in imports(module) if machine_folder(m) not in (None, mine)
                       and machine_folder(m).split('.')[1] != mine.split('.')[1])
        assert not other, f'{module} imports another machine: {other}'


def test_packages_import_downwards_only():
    for module in MODULES:
        layer = LAYERS.index(module.split('.')[0])
        up = sorted(m for m in imports(module) if LAYERS.index(m.split('.')[0]) > layer)
        assert not up, f'{module} imports a higher package: {up}'


def test_no_module_level_import_cycle():
    graph = {m: imports(m, top_level_only=True) for m in MODULES}
    state: dict[str, int] = {}

    def visit(m, path):
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                raise AssertionError('import cycle: ' + ' -> '.join(path[path.index(n):] + [n]))
            if n not in state:
                visit(n, path + [n])
        state[m] = 2
    for m in sorted(graph):
        if m not in state:
            visit(m, [m])


def declared_entry_points() -> dict[str, set[str]]:
    """group -> entry point names declared in the packages' setup.py files."""
    out: dict[str, set[str]] = {}
    for pkg in PACKAGES:
        tree = ast.parse((SRC / pkg / 'setup.py').read_text())
        for n in ast.walk(tree):
            if isinstance(n, ast.keyword) and n.arg == 'entry_points':
                eps = ast.literal_eval(n.value)
                for group, items in eps.items():
                    for item in items:
                        out.setdefault(group, set()).add(item.split('=')[0].strip())
    return out


def test_the_registry_lists_exactly_the_installed_plug_ins():
    declared = declared_entry_points()
    assert set(plugins.machine_names()) == declared[plugins.GROUP_MACHINES]
    assert {f'{m}.{f}' for m, fs in plugins.all_families().items() for f in fs} == \
        declared[plugins.GROUP_FAMILIES]
    assert set(plugins.identification_names()) == declared[plugins.GROUP_IDENTIFICATION]
    for name in plugins.machine_names():
        plugin = plugins.machine(name)
        assert plugin.name == name and plugin.interface.machine == name
        assert plugin.default_family in plugins.family_names(name)
        assert plugin.packaged_params_file().is_file()
        assert plugin.adapter_class().__name__
        assert plugin.params_loader()(None, None) is not None
        for fam in plugins.family_names(name):
            f = plugins.family(name, fam)
            assert f.packaged_params_file().is_file(), (name, fam)
            assert callable(plugins.resolve(f.make)) and callable(plugins.resolve(f.load_config))
        assert plugins.identification_model(name).name == name


def test_unknown_names_are_refused_with_the_installed_ones():
    with pytest.raises(plugins.PluginError, match='unknown machine .nope.; installed: '
                       + ', '.join(plugins.machine_names())):
        plugins.machine('nope')
    name = plugins.machine_names()[0]
    with pytest.raises(plugins.PluginError, match='known families for'):
        plugins.family(name, 'nope')


def test_setup_cfg_keeps_the_ros_layout():
    for pkg in PACKAGES:
        cfg = configparser.ConfigParser()
        cfg.read(SRC / pkg / 'setup.cfg')
        assert cfg['install']['install_scripts'].endswith(f'lib/{pkg}')
