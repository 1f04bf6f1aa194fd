"""Sphinx configuration of the qlattice_planner documentation (MyST Markdown pages, the API
reference from the numpy-style docstrings).

Build it from the repository root::

    python -m sphinx -W -b html docs/source out/docs

rosdoc2 finds this folder through ``rosdoc2.yaml`` (``sphinx_sourcedir``). The node page's
parameter table is generated here, at build time, from ``qlattice_planner/params/schema.py``
and the defaults of ``config/planner.yaml`` (:func:`parameter_table`), so it cannot drift from
what the node declares.
"""

from __future__ import annotations

import importlib
import inspect
import re
import sys
from pathlib import Path

from docutils import nodes
from sphinx.util.nodes import make_refnode

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT))   # the package of this checkout, not an installed one

project = "qlattice_planner"
author = "qlattice_planner developers"
copyright = "qlattice_planner developers, Apache-2.0"

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
]
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_generated"]   # _generated/: included by pages
myst_enable_extensions = ["dollarmath", "colon_fence", "deflist"]
myst_heading_anchors = 3

# API reference: numpy docstrings, members as each package's __all__ exports them.
autosummary_generate = True
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_member_order = "bysource"
autodoc_typehints = "description"
# annotations point at the fully qualified class (no ambiguity between two packages' names)
# and show its short name
autodoc_typehints_format = "fully-qualified"
python_use_unqualified_type_names = True
napoleon_google_docstring = False
napoleon_numpy_docstring = True
# Parameter and attribute types are prose ("array of shape (height, width)"), not references.
napoleon_use_param = False
napoleon_use_rtype = False
napoleon_use_ivar = True


def _unimportable(names: list[str]) -> list[str]:
    """The ROS interface modules this environment cannot import (not built yet, e.g. a
    checkout whose bundled nav2_msgs gained messages since setup ran): autodoc mocks them so
    that the pages of the modules that import them still build."""
    missing = []
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError:
            missing.append(name)
    return missing


autodoc_mock_imports = _unimportable(["nav2_msgs.msg", "nav2_msgs.srv", "nav2_msgs.action",
                                      "autoware_perception_msgs.msg"])
# Every cross-reference must resolve (sphinx -W turns a broken one into an error).
nitpicky = True
nitpick_ignore_regex = [
    # third-party types the docstrings and annotations name (no intersphinx: builds offline)
    (r"py:.*", r"(numpy|np|qiskit|qiskit_aer|rclpy|scipy|dask|yaml|matplotlib|PIL)\..*"),
    (r"py:.*", r"(nav_msgs|geometry_msgs|nav2_msgs|std_msgs|visualization_msgs|"
               r"autoware_perception_msgs|action_msgs|lifecycle_msgs|rcl_interfaces)\..*"),
    # the standard library (no intersphinx: builds offline)
    (r"py:.*", r"(collections\.abc|typing|pathlib|enum|dataclasses|multiprocessing|"
               r"concurrent\.futures|threading|subprocess|fractions|types)\..*"),
    (r"py:class", r"(Path|Enum|IntEnum|Fraction|Callable|Iterator|Iterable|Sequence|Mapping|"
                  r"Any|ndarray|NDArray|QuantumCircuit|T|K|V|R)"),
    (r"py:.*", r"(abc|os|argparse|io|logging|json|random|math|contextlib|weakref|"
               r"functools|itertools|signal|socket|queue|time|datetime)\..*"),
    # rclpy's Node docstrings, which PlannerNode inherits (destroy_node names its create_*)
    (r"py:func", r"create_\w+"),
    # type variables and private helpers that appear in signatures only
    (r"py:.*", r".*\.[A-Z]"),
    (r"py:.*", r"(.*\.)?_[A-Za-z]\w*"),
]

templates_path = ["_templates"]
html_theme = "alabaster"
html_title = "qlattice_planner"


def parameter_table() -> str:
    """The node's parameters as MyST tables, one per ``config/planner.yaml`` section:
    name (and Nav2 alias), type, default, what a valid value is, the field it sets, and its
    description (:func:`qlattice_planner.params.parameter_table`)."""
    from qlattice_planner.params import parameter_table as rows_of_schema

    groups: dict[str, list[str]] = {}
    for p in rows_of_schema():
        name = f"`{p.name}`" + (f" (Nav2: `{p.alias}`)" if p.alias else "")
        default = "`" + repr(p.default).replace("|", "\\|") + "`"
        description = p.description.replace("|", "\\|")
        row = (f"| {name} | {p.kind.value} | {default} | {p.requirement} | `{p.sets}` | "
               f"{description} |")
        groups.setdefault(p.group or "other", []).append(row)
    out = []
    for group, rows in groups.items():
        out += [f"### {group[0].upper()}{group[1:]}", "",
                "| parameter | type | default | valid values | sets | description |",
                "|---|---|---|---|---|---|", *rows, ""]
    return "\n".join(out)


def _write_generated(_app: object) -> None:
    generated = Path(__file__).parent / "_generated"
    generated.mkdir(exist_ok=True)
    text = parameter_table()
    target = generated / "parameters.md"
    if not target.exists() or target.read_text() != text:
        target.write_text(text)


def _located(dotted: str) -> object | None:
    """The object a dotted name denotes (the longest importable module prefix, then
    attributes), or None."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj: object = importlib.import_module(".".join(parts[:cut]))
        except Exception:   # noqa: BLE001 - any import failure: not this prefix
            continue
        try:
            for attr in parts[cut:]:
                obj = getattr(obj, attr)
        except AttributeError:
            return None
        return obj
    return None


def _candidates(node) -> list[str]:
    """Where a Python reference may point: absolute, then relative to the module and the
    packages above the one the reference is written in."""
    target = node["reftarget"].lstrip("~")
    module = node.get("py:module") or ""
    names = [] if target.startswith(".") else [target]
    parts = module.split(".") if module else []
    for cut in range(len(parts), 0, -1):
        names.append(".".join(parts[:cut]) + "." + target.lstrip("."))
    return names


def _defined_name(obj: object) -> str | None:
    """Where an object is documented: its module and qualified name (a module: its name)."""
    if inspect.ismodule(obj):
        return obj.__name__
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    return f"{module}.{qualname}" if module and qualname else None


def _exists(node) -> bool:
    """Whether a reference names something the code has, though no entry documents it alone:
    a module-level name, or an attribute of the class it is written in or names (a dataclass
    field its Attributes section describes, an instance attribute ``self.x`` its methods
    set)."""
    if any(_located(name) is not None for name in _candidates(node)):
        return True
    target = node["reftarget"].lstrip("~.")
    module, cls = node.get("py:module") or "", node.get("py:class") or ""
    owner_name, _, attr = (f"{cls}.{target}" if cls else target).rpartition(".")
    owner = _located(f"{module}.{owner_name}") if owner_name else None
    if owner is None or not inspect.isclass(owner):
        return False
    if hasattr(owner, attr):
        return True
    for klass in owner.__mro__:
        if attr in getattr(klass, "__annotations__", {}):
            return True
        try:
            source = inspect.getsource(klass)
        except (OSError, TypeError):
            continue
        if re.search(rf"\bself\.{re.escape(attr)}\s*[:=]", source):
            return True
    return False


def _resolve_reexport(app, env, node, contnode):
    """Resolve a reference to a name a package re-exports (``qlattice_planner.scenario.Scenario``)
    or a module imported (``Scenario`` inside ``backends``) to where it is defined and
    documented. A word of a prose type in a Parameters/Returns field that names nothing stays
    text; an explicit role that names nothing stays unresolved (a warning under
    ``nitpicky``: ``sphinx -W`` fails)."""
    if node.get("refdomain") != "py":
        return None
    domain = env.get_domain("py")
    for name in _candidates(node):
        obj = _located(name)
        real = None if obj is None else _defined_name(obj)
        if real and real != name:
            found = domain.find_obj(env, "", "", real, None, 0)
            if found:
                full, entry = found[0]
                return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                    contnode, full)
    # a plain name written in a module or class about a name defined elsewhere in the package
    # (``:data:`PARAMETERS``` in ``params``): resolved where exactly one documented object has it
    if not node["reftarget"].startswith("qlattice_planner."):
        found = domain.find_obj(env, node.get("py:module"), node.get("py:class"),
                                node["reftarget"].lstrip("~."), None, 1)
        found = [f for f in found if f[0].startswith("qlattice_planner.")]
        if len(found) == 1:
            full, entry = found[0]
            return make_refnode(app.builder, node["refdoc"], entry.docname, entry.node_id,
                                contnode, full)
    if not isinstance(contnode, nodes.literal):
        return contnode   # a word of a type written as prose ("array of shape (h, w)"): text
    if _exists(node):
        return contnode   # a real name without a documentation entry of its own: code text
    return None           # a role written in a docstring (:func:`x`) that names nothing


#: ``|x⟩`` (a ket) or ``|dx|`` (an absolute value): a bar that docutils would read as the
#: start of a substitution reference.
_BARS = re.compile(r"(?<![\\|])\|(?=[^|\s`][^|`]{0,40}(⟩|>|\|))")
_LITERAL = re.compile(r"(``.*?``|`[^`]*`)")


def _escape_bars(_app, _what, _name, _obj, _options, lines: list[str]) -> None:
    """Docstrings write kets and absolute values as text (``|−⟩``, ``|dx|``); outside inline
    literals their bars are escaped so that docutils does not read substitutions."""
    def escape(line: str) -> str:
        pieces = _LITERAL.split(line)
        return "".join(piece if i % 2 else _BARS.sub(r"\\|", piece)
                       for i, piece in enumerate(pieces))
    lines[:] = [escape(line) for line in lines]


def setup(app) -> None:
    """Sphinx's extension hook: generate the parameter table before reading the pages."""
    app.connect("builder-inited", _write_generated)
    app.connect("missing-reference", _resolve_reexport)
    app.connect("autodoc-process-docstring", _escape_bars)
