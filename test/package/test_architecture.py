"""Layout rules of hemo_ros, checked on its import graph (ast over the source, no imports run).

- no import cycle between the modules of hemo_ros (module-level and function-level imports
  alike, and none either when the ``if TYPE_CHECKING:`` imports are counted);
- the solver's rooms (``SOLVER_ROOMS``; their order is checked in test_layout.py) import
  nothing of ros/, io/, cli, studies/, importers/ or plotting, and never rclpy;
- the case package (hemo_ros.case.*) imports nothing of the solver;
- io (hemo_ros.io.*) imports no ROS package (rclpy, message packages, ament) and nothing of ros/;
- no private (underscore) name is imported from another module, and no module reads another
  object's private attribute (``obj._name`` where obj is not ``self``, ``cls`` or one of the
  module's own classes and functions; the exemptions are listed in ``PRIVATE_READ_EXEMPT``);
- the numpy assembly of the 1D system (``hemo_ros.oned.assembly``) is a test oracle: no
  module of the package imports it;
- the model names the case schema lists are the ones the solver implements;
- starting ``hemo-sim`` or ``hemo_node`` imports no optional part (axisymmetric model, plots,
  cohorts, ...): those are imported inside the functions that need them.
"""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2] / 'hemo_ros'
SOLVER_ROOMS = tuple(f'hemo_ros.{room}' for room in
                     ('numerics', 'laws', 'blocks', 'oned', 'axisym', 'patient'))
SOLVER_MAY_NOT_IMPORT = ('hemo_ros.ros', 'hemo_ros.io', 'hemo_ros.cli', 'hemo_ros.studies',
                         'hemo_ros.importers', 'hemo_ros.plotting', 'rclpy')
ROS_PACKAGES = ('rclpy', 'rcl_interfaces', 'builtin_interfaces', 'std_msgs', 'sensor_msgs',
                'diagnostic_msgs', 'rosgraph_msgs', 'ament_index_python', 'rosidl_runtime_py',
                'rosbag2_py', 'hemo_ros.ros')


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT.parent).with_suffix('').parts)
    if parts[-1] == '__init__':
        parts.pop()
    return '.'.join(parts)


MODULES = {_module_name(p): p for p in sorted(ROOT.rglob('*.py'))}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == 'TYPE_CHECKING') or (
        isinstance(test, ast.Attribute) and test.attr == 'TYPE_CHECKING')


def _imports(tree: ast.AST, in_functions: bool = True, type_checking: bool = False):
    """Import nodes of ``tree``, skipping ``if TYPE_CHECKING:`` blocks unless
    ``type_checking`` (and function bodies unless ``in_functions``)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        if not in_functions and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            continue
        if isinstance(node, ast.If) and _is_type_checking(node) and not type_checking:
            todo.extend(node.orelse)
            continue
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            yield node
        todo.extend(ast.iter_child_nodes(node))


def _edges(name: str, in_functions: bool = True,
           type_checking: bool = False) -> list[tuple[str, str, int]]:
    """(imported module, imported name or '', line) of every import in module ``name``
    (without those inside functions unless ``in_functions``, and without the ``if
    TYPE_CHECKING:`` ones unless ``type_checking``)."""
    path = MODULES[name]
    out = []
    for node in _imports(ast.parse(path.read_text(), str(path)), in_functions, type_checking):
        if isinstance(node, ast.Import):
            out += [(a.name, '', node.lineno) for a in node.names]
            continue
        base = node.module or ''
        if node.level:
            package = name if path.name == '__init__.py' else name.rpartition('.')[0]
            for _ in range(node.level - 1):
                package = package.rpartition('.')[0]
            base = f'{package}.{base}' if base else package
        for a in node.names:
            sub = f'{base}.{a.name}'
            out.append((sub, '', node.lineno) if sub in MODULES else
                       (base, a.name, node.lineno))
    return out


EDGES = {name: _edges(name) for name in MODULES}


def _loaded_at_start(entry: str) -> set[str]:
    """Modules (hemo_ros and third-party top-level names) imported by ``import entry``."""
    top_level = {name: [m for m, _, _ in _edges(name, in_functions=False)] for name in MODULES}
    loaded, todo = set(), [entry]
    while todo:
        name = todo.pop()
        if name in loaded:
            continue
        loaded.add(name)
        if name in MODULES:
            parents = [name.rsplit('.', k)[0] for k in range(1, name.count('.') + 1)]
            todo += parents + top_level[name]
        else:
            loaded.add(name.partition('.')[0])
    return loaded


def _graph(edges: dict | None = None) -> dict[str, set[str]]:
    return {name: {m for m, _, _ in out if m in MODULES and m != name}
            for name, out in (edges or EDGES).items()}


def _cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def _within(module: str, package: str) -> bool:
    return module == package or module.startswith(package + '.')


def test_the_graph_sees_every_module():
    assert {'hemo_ros.case.schema', 'hemo_ros.patient.model', 'hemo_ros.axisym.coupled',
            'hemo_ros.axisym.case', 'hemo_ros.ros.node', 'hemo_ros.cli'} <= set(MODULES)
    assert 'hemo_ros.case.schema' in _graph()['hemo_ros.case.load']


def test_no_import_cycles():
    assert _cycles(_graph()) == []


def test_no_import_cycles_counting_type_checking_imports():
    """No pair of modules imports each other even for annotations (e.g. a model and its
    compiled stepper)."""
    assert _cycles(_graph({n: _edges(n, type_checking=True) for n in MODULES})) == []


def test_cycle_finder_finds_a_cycle():
    assert _cycles({'a': {'b'}, 'b': {'c'}, 'c': {'a'}, 'd': {'a'}}) == [['a', 'b', 'c']]


@pytest.mark.parametrize('package, forbidden', [
    *((room, SOLVER_MAY_NOT_IMPORT) for room in SOLVER_ROOMS),
    ('hemo_ros.case', SOLVER_ROOMS + ('hemo_ros.ros', 'hemo_ros.io', 'hemo_ros.cli',
                                      'hemo_ros.studies', 'hemo_ros.importers')),
    ('hemo_ros.io', ROS_PACKAGES),
])
def test_forbidden_imports(package, forbidden):
    bad = [f'{name}:{line} imports {target}'
           for name, edges in EDGES.items() if _within(name, package)
           for target, _, line in edges if any(_within(target, f) for f in forbidden)]
    assert bad == []


def test_no_private_names_across_modules():
    bad = [f'{name}:{line} imports {imported} from {target}'
           for name, edges in EDGES.items()
           for target, imported, line in edges
           if _within(target, 'hemo_ros') and target != name
           and (imported.startswith('_') or target.rpartition('.')[2].startswith('_')
                and not target.endswith('__init__'))]
    assert bad == []


#: Private attributes of third-party code that have no public equivalent, per module.
PRIVATE_READ_EXEMPT = {
    # the subparsers action's type, for an annotation only (argparse exports no public name)
    'hemo_ros.cli': {'argparse._SubParsersAction'},
    # numba.pycc chooses ISA features by CPU name; the build swaps in the JIT's host-feature
    # query so both compile the same instructions (numba has no option for it)
    'hemo_ros.oned.aot': {'codegen.AOTCPUCodegen._customize_tm_features',
                            'codegen.CPUCodegen._get_host_cpu_features'},
    # numba keys a kernel's cache entry by its own source file only; kernels that inline the
    # tube laws of other files add those files to the key (numba has no public hook for it)
    'hemo_ros.numerics.jit': {'cache_file._source_stamp'},
}


#: The public methods and attributes of named tuples (their underscore avoids field names).
NAMEDTUPLE_API = {'_fields', '_field_defaults', '_replace', '_asdict', '_make'}


def _own_names(tree: ast.Module) -> set[str]:
    """Classes, functions and assigned names at the top level of a module, and self / cls."""
    names = {'self', 'cls'}
    for node in tree.body:
        if isinstance(node, (ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            names.add(node.name)
        elif isinstance(node, ast.Assign):
            names |= {t.id for t in node.targets if isinstance(t, ast.Name)}
    return names


def _private_reads(source: str, filename: str = '<source>') -> list[tuple[int, str]]:
    """(line, expression) of every ``obj._name`` of ``source`` whose obj is not its own."""
    tree = ast.parse(source, filename)
    own = _own_names(tree)
    return [(node.lineno, ast.unparse(node)) for node in ast.walk(tree)
            if isinstance(node, ast.Attribute) and node.attr.startswith('_')
            and not (node.attr.startswith('__') and node.attr.endswith('__'))
            and node.attr not in NAMEDTUPLE_API
            and not (isinstance(node.value, ast.Name) and node.value.id in own)]


def test_private_read_finder():
    source = ('class A:\n    def f(self, other):\n'
              '        return self._a, A._b, other._c, self.x._d, other.__class__, '
              'other._fields\n')
    assert _private_reads(source) == [(3, 'other._c'), (3, 'self.x._d')]


def test_no_private_attribute_reads_across_modules():
    bad = [f'{name}:{line} reads {expr}' for name, path in MODULES.items()
           for line, expr in _private_reads(path.read_text(), str(path))
           if expr not in PRIVATE_READ_EXEMPT.get(name, ())]
    assert bad == []


def test_the_numpy_assembly_is_a_test_oracle_only():
    """The compiled kernels are the production evaluation; ``assembly`` only tests import."""
    oracle = 'hemo_ros.oned.assembly'
    assert oracle in MODULES
    assert [f'{name}:{line}' for name, edges in EDGES.items() if name != oracle
            for target, _, line in edges if target == oracle] == []


#: Parts a start of ``hemo-sim`` or ``hemo_node`` does not need; each is imported inside the
#: functions that use it (the axisymmetric package alone is ~20 ms of a 1D start, matplotlib
#: ~0.4 s, numba ~0.2 s: imported by the first kernel run on the JIT, hemo_ros.numerics.jit).
#: rclpy and mcap are optional for hemo-sim only.
OPTIONAL = ('hemo_ros.axisym', 'hemo_ros.axisym.coupled', 'hemo_ros.plotting',
            'hemo_ros.cohort', 'hemo_ros.studies', 'hemo_ros.importers', 'matplotlib', 'dask',
            'distributed', 'h5py', 'rosbags', 'foxglove', 'websockets', 'numba', 'llvmlite')


@pytest.mark.parametrize('entry, optional', [
    ('hemo_ros.cli', OPTIONAL + ('hemo_ros.ros', 'rclpy', 'mcap', 'hemo_ros.io.mcap_log')),
    ('hemo_ros.ros.node', OPTIONAL),
])
def test_entry_points_start_without_optional_parts(entry, optional):
    loaded = _loaded_at_start(entry)
    assert {'hemo_ros.oned.simulation', 'numpy', 'yaml'} <= loaded
    assert sorted(m for m in loaded if any(_within(m, p) for p in optional)) == []


def test_schema_names_match_the_solver_registries():
    from hemo_ros.case import BLOOD_PARAMETERS, WALL_TYPES
    from hemo_ros.laws.blood import BLOOD_MODELS, model_parameters
    from hemo_ros.laws.wall import WALL_MODELS
    assert set(WALL_TYPES) == set(WALL_MODELS)
    assert list(BLOOD_PARAMETERS) == list(BLOOD_MODELS)
    assert {m: model_parameters(m) for m in BLOOD_MODELS} == BLOOD_PARAMETERS


def test_both_models_keep_the_model_protocol():
    from hemo_ros.axisym.coupled import CoupledSimulation
    from hemo_ros.oned.simulation import Simulation
    from hemo_ros.patient.model import Model
    members = {n for n in vars(Model) if not n.startswith('_')} | set(Model.__annotations__)
    for cls in (Simulation, CoupledSimulation):
        missing = sorted(n for n in members - {'t'} if not hasattr(cls, n))
        assert missing == [], cls.__name__
